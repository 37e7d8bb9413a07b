#pragma once
// The ground at an excavation site as the unit's BACK camera sees it, rendered by ray casting, independent of the
// unit's GLES renderer (render/gl is not used), so the unit's drawing can be measured against it.
//
// Scene (the ground frame IS the marker frame: x, y on the ground, z up, origin at the marker layout's centre):
//   - the soil plane z = 0 with a procedural albedo (seeded fBm value noise, brown RGB, albedo 0.15..0.35), or a
//     constant albedo;
//   - a trench: the axis-aligned pit [x0, x1] x [y0, y1] x [-depth, 0]; its four walls and floor are ray-cast
//     geometry (the edge shadows the pit);
//   - stones: ellipsoids (yawed about z), usually partly buried (centre z < the vertical semi-axis), grey albedo;
//   - AprilTags printed flat on the ground: the family's bitmap (tracking::tagBitmap) with its white border;
//     `tagSize_m` is the black border's edge as in tracking::tagTarget; reflectance white 0.85, black 0.04. A tag's
//     frame is the marker frame turned by `yaw` about z and moved to `centre` (T_marker_tag below): at yaw 0 and the
//     origin it IS the marker frame of tracking/tag_pose.hpp (x right, y up as printed, z out of the tag = up);
//   - grey cards lying flat on the ground: squares of `size_m` edge, turned by `yaw` about z, at `centre`, of a
//     constant linear-RGB albedo (0.18 neutral: a photographer's grey card). Drawn like the tags — flat, no
//     thickness, casting no shadow, lit exactly as the ground around them (sun · V_sun + sky · O, Lambertian) — so
//     a card's radiance is 0.18/π · (E_sun cos θ · V_sun + E_sky(up) · O). Tags are drawn over cards where they
//     overlap; the part of a card over the pit is not drawn (as a tag's).
//
// Image model (Lambertian, one bounce, per sample of the pixel's N x N stratified grid, then the box average):
//
//   L(p) = ρ(p)/π · ( E_sun · max(0, n·l) · V_sun(p)                                      (directional sun)
//                   + max(0, E_sky(n)) · O(p)                                             (sky, SH irradiance)
//                   + I_lamp · S(ω) · max(0, n·ω) / d² · V_lamp(p) )                      (point / spot lamp)
//
//   E_sky(n) = Σ_lm Â_l L_lm Y_lm(n), Â_0 = π, Â_1 = 2π/3, Â_2 = π/4 (Ramamoorthi & Hanrahan 2001, eq. 7-8), from the
//   sky's radiance SH L_lm (bands 0..2, conventions.hpp: real, orthonormal, Condon–Shortley phase).
//   V_sun, V_lamp: shadow rays against the stones and the trench walls/floor (tags and cards are flat: they cast
//   none).
//   O(p): the sky's openness, an analytic approximation of its visibility: inside the pit, the exact cosine-weighted
//   view factor of the pit's opening (Lambert's polygon formula, F = 1/(2π) Σ_i γ_i n·(R_i × R_{i+1})/|R_i × R_{i+1}|,
//   the pit being convex) — a uniform-sky approximation for a sky that is not uniform; on the ground and the pit,
//   minus Σ_stones max(0, n·ŵ)(r/|w|)² (the cosine-weighted solid angle of a sphere of radius r at w, scaled by the
//   stone's fraction above ground, faded out from 4 r to 8 r); stones above ground: 1 (in the pit: the opening's
//   view factor for an upward normal). O is smooth, so it is evaluated once per pixel and surface (ground, each pit
//   face), at the first of the pixel's samples that meets it; with supersample 1 it is exact at the sample.
//   Pixels whose ray meets nothing (it looks above the horizon) show the sky's SH radiance Σ L_lm Y_lm(d) (≥ 0, no
//   sun disk).
//
// Radiometric units: one relative system, stated once. If the sun's irradiance is in unit U (klux from
// skyLighting(), or W/m²), the sky's radiance SH is in U/sr (kcd/m²), the lamp's intensity in U·m²/sr (kcd, or W/sr)
// and the output radiance in U/sr. encodeFrame's gain maps radiance to the sensor's [0, 1] (1 = clip).
//
// Camera: tracking::CameraIntrinsics (OpenCV frame: x right, y down, z forward; pixel (u, v) at the centre of the
// top-left pixel is (0, 0)); lens distortion, when present, is inverted per sample by OpenCV's fixed-point
// iteration. Pose T_marker_cam maps camera points into the marker frame (conventions.hpp). The radiance image is
// CV_32FC3 in OpenCV's B, G, R order.
//
// Not modelled: inter-reflections (the pit's walls do not light each other; the sky SH's ground part lights stones
// from below), the sky's occlusion by stones on stones, the sun's disk and penumbra (a point sun: hard shadows),
// specular reflection, wet soil, vignetting, rolling shutter, depth of field, a tag's thickness, tags over the pit
// (the part over the opening is not drawn), the person's and the unit's own shadow, a camera under the ground (its
// pixels are black).
//
// Purity and threads: every function is pure (const inputs, no globals) and thread-safe; renderGroundRows writes
// only its rows, and a pixel's value depends only on the pixel, so any split of the rows across threads gives the
// same bytes as one call over the whole image. No allocation per pixel.
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/tag_detector.hpp"

namespace facelight::synth {

inline constexpr double kTagWhiteAlbedo = 0.85;
inline constexpr double kTagBlackAlbedo = 0.04;

/// Albedo per step of a SoilTexture byte (albedo = byte · step, so 0..0.5 in 255 steps).
inline constexpr double kSoilAlbedoStep = 0.5 / 255;

/// A tileable soil albedo texture over the ground (linear RGB albedo per texel, wraps with period size·texel_m),
/// bilinearly filtered, texel centres at (i + ½, j + ½)·texel_m. Bytes, not floats: 4 MB at 1024², which the ray
/// caster's scattered reads keep in cache far better than 12 MB of floats.
struct SoilTexture {
  int size = 0;                    ///< texels along each side (a power of two)
  double texel_m = 0;              ///< metres per texel
  std::vector<std::uint8_t> rgba;  ///< size·size·4 bytes, row j (along y) by column i (along x): R G B (· step), 255
};

/// Seeded fBm of value noise (6 octaves, lattice 64 texels down to 2) over a brown base: albedo 0.15..0.35 in
/// luminance, a slower second noise shifting the hue between reddish and greyish brown. Deterministic by seed.
[[nodiscard]] std::shared_ptr<const SoilTexture> makeSoilTexture(std::uint64_t seed, int size = 1024,
                                                                 double texel_m = 0.005);

struct GroundTrench {
  bool present = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  ///< metres, x0 < x1, y0 < y1
  double depth_m = 0;                     ///< > 0
  double albedoScale = 0.85;              ///< the pit's soil is the ground's texture times this (fresh, darker)
};

struct GroundStone {
  Vec3 centre{0, 0, 0};           ///< metres, marker frame; z below radii.z() for a partly buried stone
  Vec3 radii{0.1, 0.1, 0.1};      ///< semi-axes, metres, along the stone's x, y (turned by yaw) and z
  double yaw = 0;                 ///< radians about z
  Vec3 albedo{0.35, 0.35, 0.35};  ///< linear RGB
};

struct GroundTag {
  int id = -1;
  double tagSize_m = 0;   ///< the black border's edge
  Vec2 centre{0, 0};      ///< metres, marker frame
  double yaw = 0;         ///< radians about z, from the marker frame's x to the tag's x
  cv::Mat bitmap;         ///< CV_8UC1 totalWidth² cells (tracking::tagBitmap), 0 black, 255 white
  int widthAtBorder = 0;  ///< cells across the black border square
};
/// A tag of `family` lying on the ground. Errors: id outside the family, non-positive size, a reversed-border family.
[[nodiscard]] Result<GroundTag> makeGroundTag(const tracking::TagFamilyInfo& family, int id, double tagSize_m,
                                              const Vec2& centre, double yaw);
/// A grey card lying flat on the ground (z = 0): the square of edge `size_m` centred at `centre`, its edges along
/// the marker frame's x and y turned by `yaw` about z.
struct GroundCard {
  Vec2 centre{0, 0};              ///< metres, marker frame
  double size_m = 0.20;           ///< the square's edge, metres
  double yaw = 0;                 ///< radians about z
  Vec3 albedo{0.18, 0.18, 0.18};  ///< linear RGB, in [0, 1]
};
/// The card's four corners in the marker frame, counter-clockwise seen from above, starting at (−h, −h).
[[nodiscard]] std::array<Vec3, 4> cardCornersInMarker(const GroundCard& card);

/// T_marker_tag of a ground tag: translation (centre, 0) · R_z(yaw).
[[nodiscard]] Iso3 tagPose(const GroundTag& tag);
/// The tag's four black-border corners in the marker frame, in the detector's order (tracking::tagCornerPoints).
[[nodiscard]] std::array<Vec3, 4> tagCornersInMarker(const GroundTag& tag);

struct GroundScene {
  std::shared_ptr<const SoilTexture> soil;  ///< null: the constant soilAlbedo
  Vec3 soilAlbedo{0.25, 0.2, 0.15};         ///< linear RGB, used when soil is null
  GroundTrench trench;
  std::vector<GroundStone> stones;
  std::vector<GroundTag> tags;
  std::vector<GroundCard> cards;  ///< drawn under the tags
};

/// The default site: tag36h11 id 0, 0.16 m, at the origin (yaw 0); a trench 2 m wide along x whose near edge is
/// 1.0 m beyond the tag (y ∈ [1.0, 2.5], 0.6 m deep); ONE real grey card (defaultRealCard: 0.20 m, albedo 0.18
/// neutral, centred at (0.35, −0.45) m, yaw 0) and a spot (0.75, −0.05) m kept free for the VIRTUAL card of the same
/// size (defaultVirtualCard: the unit draws it there, the simulator writes its placement for the daemon) so the two
/// compare side by side in one picture; 3..6 stones (radii 4..15 cm, partly buried) around, clear of the tag, the
/// trench and both card spots (by 0.10 m beyond a card's half diagonal plus the stone's largest radius); the soil
/// texture from `seed`. The spots: both outside the shadow of the find the daemon stands on the tag by default
/// (gl::siteModel column_drum, 0.40 m radius, 0.60 m tall: the session's sun comes from (0.72, 0.70) in the marker
/// frame's ground plane, so its shadow runs towards −x −y; both cards lie ≥ 0.56 m from that axis, whatever the sun's
/// elevation), on the camera's side of it (not hidden behind it), and where the session's back camera (firmware/sim,
/// ~2.3 m from the tag) sees a card's inner half in ≥ 94 % of the frames in which it sees the marker (a 20-s
/// session's back poses, truth.csv marker_cam_*).
[[nodiscard]] Result<GroundScene> defaultSiteScene(std::uint64_t seed);
/// The real card of the default site (in its `cards`).
[[nodiscard]] GroundCard defaultRealCard();
/// The spot of the default site's virtual card (not in its `cards`: nothing real lies there).
[[nodiscard]] GroundCard defaultVirtualCard();

struct GroundLamp {
  bool present = false;
  Vec3 position_m{0, 0, 1.5};  ///< marker frame
  Vec3 intensity{0, 0, 0};     ///< RGB radiant/luminous intensity, U·m²/sr (see the units above)
  Vec3 spotAxis{0, 0, 0};      ///< unit, the beam's direction; zero: an isotropic point lamp
  double spotInner = 0.5;      ///< radians: full intensity inside this half-angle
  double spotOuter = 0.7;      ///< radians: none outside; smoothstep between
};

struct GroundLighting {
  Vec3 sunDirection{0, 0, 1};   ///< marker frame, unit, towards the sun
  Vec3 sunIrradiance{0, 0, 0};  ///< RGB, on a plane facing the sun, unit U (klux from skyLighting)
  bool sunVisible = false;      ///< false: clouded, shaded or night (no sun term)
  ShRgb skyRadiance;            ///< the sky's (and the far ground's) radiance, SH bands 0..2, marker frame, U/sr
  GroundLamp lamp;
};

/// Sun and sky from render/sky for a sun direction in the marker frame (z up): the Preetham clear sky of
/// `turbidity` and the CIE overcast sky, projected to SH (sky::projectSky, bands 0..2) and mixed as
/// (1 − f)·clear + f·overcast for the overcast fraction f ∈ [0, 1]; the sun's irradiance is the clear sky's (Preetham
/// transmittance, klux) times (1 − f), visible when the sun is up and f < 1. Both sky models depend only on the
/// angles to the zenith and to the sun, so feeding them the marker-frame sun gives the sky in the marker frame.
/// Units: klux (sun), kcd/m² (sky). Errors: a non-finite or zero sun, f outside [0, 1], the sky's own errors.
[[nodiscard]] Result<GroundLighting> skyLighting(const Vec3& sunDirection_marker, double turbidity,
                                                 double overcastFraction, double groundAlbedo = 0.2);

/// The sky's irradiance on the ground plane as the renderer lights the ground and the cards with it: E_sky(up) =
/// max(0, Σ Â_l L_lm Y_lm(+z)) per channel (U, as the sun's). NaN when the lighting is invalid.
[[nodiscard]] Vec3 skyIrradianceUp(const GroundLighting& lighting);
/// The openness O the renderer gives a ground point (x, y, 0) outside the pit: 1 − the stones' occlusion (above),
/// clamped at 0. NaN when the scene is invalid.
[[nodiscard]] double groundOpenness(const GroundScene& scene, const Vec2& point);
/// Does the sun reach the ground point (x, y, 0) (V_sun, the renderer's shadow ray; false without a visible sun)?
[[nodiscard]] bool sunReachesGround(const GroundScene& scene, const GroundLighting& lighting, const Vec2& point);

struct GroundRenderSettings {
  int supersample = 2;  ///< N: N x N stratified samples per pixel (sub-cell centres), box filter; 1..8
  bool jitter = false;  ///< jitter each sample inside its sub-cell by a hash of (pixel, sample): no moiré, same bytes
};

/// Render rows [row0, row1) of the linear radiance image into `radiance` (CV_32FC3, B G R, the camera's size;
/// allocated by the caller; other rows untouched). Errors: invalid camera, bad rows, a wrong image, bad settings or
/// scene (trench with x0 >= x1, non-positive radii, ...).
[[nodiscard]] Status renderGroundRows(const GroundScene& scene, const GroundLighting& lighting,
                                      const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam,
                                      const GroundRenderSettings& settings, int row0, int row1, cv::Mat& radiance);
/// The whole linear radiance image (CV_32FC3, B G R), one thread.
[[nodiscard]] Result<cv::Mat> renderGround(const GroundScene& scene, const GroundLighting& lighting,
                                           const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam,
                                           const GroundRenderSettings& settings = {});

/// The ray of pixel (u, v): origin (the camera centre) and unit direction in the marker frame — the renderer's own
/// inverse of the camera model (distortion inverted as in the renderer).
struct Ray {
  Vec3 origin{0, 0, 0};
  Vec3 direction{0, 0, 1};
};
[[nodiscard]] Ray pixelRay(const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam, double u, double v);

/// The sensor: exposure, blur during the exposure, noise, gamma, 8 bits.
///   s = gain · L (after the motion blur of the linear image), s' = s + N(0, s/fullWell_e + readNoise²) (shot + read,
///   in [0, 1] units), pixel = round(255 · clamp(s', 0, 1)^(1/gamma)).
struct SensorSettings {
  double gain = 1;              ///< radiance (U/sr) to [0, 1]
  double gamma = 2.2;           ///< the encoding's gamma (>= 1; 1 = linear)
  double readNoise = 0;         ///< σ of the read noise, [0, 1] units (1/255 ≈ one grey level)
  double fullWell_e = 0;        ///< electrons at s = 1 for the shot noise; 0: no shot noise
  std::uint64_t noiseSeed = 0;  ///< the noise is a hash of (seed, pixel): deterministic, any thread split
  double motionBlur_px = 0;     ///< linear blur length (tracking::motionBlur box kernel); <= 1: none
  double motionBlurAngle = 0;   ///< radians from the image's +x
};
/// The 8-bit BGR frame (CV_8UC3) of a linear radiance image (CV_32FC3). Errors: wrong type, gain/gamma/noise < 0.
[[nodiscard]] Result<cv::Mat> encodeFrame(const cv::Mat& radiance, const SensorSettings& sensor);

}  // namespace facelight::synth
