#pragma once
// Rendering a face whose light is known exactly, for `facelight-eval synth` (firmware/eval/synth_eval.hpp) and the
// field session (facelight-sim): a pure function of the face, the lighting, the head rotation and a seed (no I/O, no
// clocks), unit-tested in tests/light/synth_render_test.
//
// Image model (the shading estimator's own, shading_estimator.hpp, but on the *true* face, not the mean model):
//
//   I(p) = ρ(p) · ( Σ_k s_k · max(n(p)·l_k, 0) · V(p, l_k)  +  Σ_j A_l(j) · L_j · Y_j(n(p)) )
//
// n: the face's normal in the camera frame (the head-frame normal rotated by R_cam_head); l_k, s_k: direction
// (towards the light, camera frame) and irradiance at normal incidence of light k; V: cast-shadow visibility by
// ray-marching the face's depth map in the head frame (a height field: the ray towards the light is blocked where it
// passes behind the surface, the test Max 1988's horizon map tabulates); L_j: incident radiance of the ambient light
// in real SH (bands 0..2, conventions.hpp), Y_j: the SH basis, A_l = π, 2π/3, π/4 the clamped-cosine convolution
// (Ramamoorthi & Hanrahan 2001, Eq. 8–9), so the ambient irradiance is Σ A_l L_j Y_j(n) and ambient light is not
// occluded (no ambient occlusion — as in the estimator's model). Then an exposure gain, sensor noise
// (σ² = read² + gain·I, Gaussian approximation of shot noise; Healey & Kondepudy 1994), the output gamma
// v = 255 (I/255)^(1/γ), rounding and clipping to 0..255.
//
// Head rotation: the face is rotated by R about its centroid and projected orthographically into a camera view
// (a z-buffered rasterisation of the depth map's two triangles per pixel quad), the view gets the noise, then the
// crop-frame image is resampled from the view at each crop pixel's rotated position (an inverse warp with the true
// depth: the ideal 3-D frontalisation). Pixels the rotation hides (the far cheek behind the nose) show what hides
// them, as a real frontalised crop would.
#include <cstdint>
#include <functional>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/light/face_model.hpp"
#include "facelight/light/photometric_stereo.hpp"

namespace facelight::synth {

/// A face to render, in the crop frame (x right, y down, z into the head; one unit = one pixel). Every pixel carries a
/// surface: where photometric stereo failed (eyes, nostrils, hair, background) the normal and depth are filled from
/// the nearest fitted pixels and the albedo is dark.
struct TrueFace {
  int width = 0, height = 0;
  std::vector<Vec3f> normal;        ///< head frame, unit
  std::vector<float> albedo;        ///< image levels per unit irradiance
  std::vector<float> depth;         ///< pixels, + into the head
  std::vector<std::uint8_t> valid;  ///< 1 where the surface was measured (not filled)
  [[nodiscard]] std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
};

struct TrueFaceSettings {
  double maxGradient = 4.0;   ///< depth integration clamp (light::integrateNormals)
  double holeAlbedo = 0.25;   ///< albedo of filled pixels, relative to the median measured albedo
  int smoothIterations = 20;  ///< Jacobi smoothing of the filled normals
};

/// A subject's photometric-stereo surface as a renderable face: depth from light::integrateNormals (Horn & Brooks
/// 1986), holes filled breadth-first from the measured pixels (each filled pixel takes the mean normal and the deepest
/// depth of its already-known 4-neighbours), then the filled normals smoothed.
[[nodiscard]] TrueFace trueFaceFromSurface(const light::SubjectSurface& s, const TrueFaceSettings& settings = {});
/// A face model (any scale) as a renderable face: its normals, albedo and depth, holes filled the same way.
[[nodiscard]] TrueFace trueFaceFromModel(const light::FaceModel& m, const TrueFaceSettings& settings = {});

struct Lighting {
  std::vector<DirectionalLight> lights;  ///< camera frame; `intensity` = irradiance at normal incidence
  Sh9 ambient{};                         ///< incident radiance, camera frame
};

struct RenderSettings {
  Quat R_cam_head = Quat::Identity();  ///< head rotation (FaceObservation's)
  double exposure = 1;                 ///< gain on ρ·E before noise
  double readNoise = 0;                ///< σ in 8-bit levels
  double shotGain = 0;                 ///< variance per level of signal
  double gamma = 1;                    ///< output encoding exponent (1: linear like Yale B; 2.2: sRGB-like)
  bool castShadows = true;
  std::uint64_t seed = 0;  ///< noise
  /// With a head rotation: true returns the view warped back into the crop frame with the subject's true depth (a
  /// perfect 3-D registration); false returns the camera's view itself (background 0), which the estimator must
  /// register (see viewTransform).
  bool frontalise = true;
};

/// The camera view of a turned head: rotation about the measured face's centroid c, orthographic projection —
/// a crop-frame point P = (x, y, depth) appears at (R·(P − c) + c)_xy.
struct ViewTransform {
  Mat3 R = Mat3::Identity();
  Vec3 c = Vec3::Zero();
  [[nodiscard]] Vec3 apply(const Vec3& p) const { return R * (p - c) + c; }
};
[[nodiscard]] ViewTransform viewTransform(const TrueFace& f, const Quat& R_cam_head);

/// Irradiance Σ_j A_l L_j Y_j(n) of SH radiance L at the unit normal n (may be negative for a ringing SH).
[[nodiscard]] double shIrradiance(const Sh9& radiance, const Vec3& n);
/// Projects a radiance function of the direction onto SH bands 0..2 by quadrature over `samples` Fibonacci points
/// (equal-area weights 4π/N).
[[nodiscard]] Sh9 projectRadiance(const std::function<double(const Vec3&)>& radiance, int samples = 4000);
/// The vector irradiance (Gershun's light vector ∫ L(ω) ω dω) of the SH radiance plus the directional lights.
[[nodiscard]] Vec3 lightVector(const Lighting& lighting);

/// Cast-shadow visibility of head-frame direction l at pixel (x, y): 1 unless the ray towards the light passes behind
/// the depth map (by more than `bias` pixels), ray-marched in half-pixel steps with bilinear depth.
[[nodiscard]] bool visibleFrom(const TrueFace& f, int x, int y, const Vec3& lHead, double bias = 0.3);

/// ρ·E per pixel in the head's crop frame, before exposure, noise and clipping (the noiseless linear image), with the
/// normals rotated by R into the camera frame (the lights and the ambient are camera-frame quantities).
[[nodiscard]] std::vector<double> shadeLinear(const TrueFace& f, const Lighting& lighting, const Quat& R_cam_head,
                                              bool castShadows);

/// The 8-bit image in the crop frame (width × height of the face, stride = width): shadeLinear, then renderFromLinear.
[[nodiscard]] std::vector<std::uint8_t> renderImage(const TrueFace& f, const Lighting& lighting,
                                                    const RenderSettings& s);
/// Exposure, (with a head rotation: the camera view and the warp back,) noise, gamma and clipping of a shadeLinear
/// image computed with the same R_cam_head.
[[nodiscard]] std::vector<std::uint8_t> renderFromLinear(const TrueFace& f, const std::vector<double>& linear,
                                                         const RenderSettings& s);

/// The camera's view of a shadeLinear image computed with the same R_cam_head, before any sensor step: the linear
/// value of the surface each view pixel sees (bilinear in the crop frame), NaN where it sees no face. Same size as the
/// crop; what renderFromLinear turns into pixels.
[[nodiscard]] std::vector<double> viewLinear(const TrueFace& f, const std::vector<double>& linear,
                                             const Quat& R_cam_head);

/// The exposure that puts the `quantile` of the measured pixels' ρ·E at `level` (8-bit levels).
[[nodiscard]] double exposureFor(const TrueFace& f, const std::vector<double>& linear, double quantile, double level);

}  // namespace facelight::synth
