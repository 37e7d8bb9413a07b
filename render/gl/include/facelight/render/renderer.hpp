#pragma once
// The GLES 3.0 renderer of the virtual finds over the back-camera picture (thesis ch. 4; DESIGN.md §1).
//
// Light model (all in the world frame = the marker frame, z up):
//   sky  — SH radiance coefficients (bands chosen per scene), applied through each vertex's transfer vector in the
//          VERTEX shader: L_sky,c = Σ_i T_i(p) L_c,i (render/prt/transfer.hpp; the lighting is rotated into the
//          object frame by the sh::Rotation of R_world_objectᵀ, cached per object while pose and light are still);
//   sun  — a directional light kept out of the SH (numerics.md §1.5: its ringing makes negative light), shaded per
//          fragment as (ρ/π) E_sun max(n·s, 0) V_sun, V_sun from a shadow map (self-shadowing);
//   real ground — the marker plane z = 0 is a shadow catcher: it multiplies the camera picture by the fraction of
//          ground irradiance the virtual objects leave, (E_sun cosθ V_sun + E_sky)/(E_sun cosθ + E_sky), so the
//          real ground darkens where the virtual object's shadow falls (differential rendering, Debevec 1998, with
//          sky occlusion of the ground ignored). The ratio is applied to the display-referred picture as
//          ratio^(1/γ) of the picture's encoding (shadowRatioExponent: 1/2.2 unless a camera mapping says).
//   tone mapping — last: Reinhard et al. 2002 global operator (eq. 2 and 4, luminance Rec. 709) on the object's
//          HDR radiance per fragment, with the log-average taken over the object's vertices (thesis eq. 4.7),
//          then sRGB encoding — or, with ToneMapping::camera set (a photometric back camera, issue 28), the
//          camera's own mapping: its exposure and white balance to the sensor's signal, clipped, then its
//          encoding, so the find reads what a real surface of its albedo under that light reads in the picture.
//          The camera picture is already display-referred and is not tone mapped.
//   Lambert mode (benchmark baseline): no transfer; the vertex shader uses albedo·(E_sky,DC + sun) only.
//   albedo — a procedural model's (an asset without uvs, colours or an excluded receiver albedo: every version-1
//          asset) is its uniform albedo, applied in the vertex shader as always. A scan's (version 2) is per
//          fragment: its texture (uploaded as GL_SRGB8 with its mip chain, sampled GL_LINEAR_MIPMAP_LINEAR, so the
//          GPU decodes to linear light and filters there), else its interpolated vertex colours, else the uniform
//          albedo; it multiplies the sky radiance where the transfer left the albedo out (1 channel, or 3 channels
//          with PrtAsset's transfer.receiverAlbedoIncluded false) and always the sun's.
//   multisampling — RendererOptions::samples > 1: the main pass (picture, ground, finds) is drawn into a
//          multisampled renderbuffer framebuffer (colour in the target's format, depth 24) and resolved into the
//          target by glBlitFramebuffer; the samples are clamped to GL_MAX_SAMPLES (1 where it has none).
//
// Threading: render thread only, with the output's GLES 3 context current (Output::beginFrame()).
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "facelight/core/image.hpp"
#include "facelight/render/gl_camera.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/sh_coeffs.hpp"

namespace facelight::gl {

inline constexpr int kMaxRenderBand = 8;  ///< 81 coefficients per channel in the vertex shader's uniforms

struct SceneLight {
  sh::CoeffsRgb sky;  ///< sky radiance, world frame (may be empty: no sky)
  bool sunEnabled = true;
  Vec3 sunDirection{0, 0, 1};   ///< unit, world frame, towards the sun
  Vec3 sunIrradiance{0, 0, 0};  ///< RGB irradiance on a plane facing the sun (same units as the sky radiance·sr)
  bool sunShadows = true;       ///< shadow map on (self-shadowing and the shadow catcher)
  friend bool operator==(const SceneLight& a, const SceneLight& b) {
    return a.sky.channel == b.sky.channel && a.sunEnabled == b.sunEnabled && a.sunDirection == b.sunDirection &&
           a.sunIrradiance == b.sunIrradiance && a.sunShadows == b.sunShadows;
  }
};

enum class ShadingModel { Transfer, Lambert };

/// The back camera's own mapping of scene radiance to its pixels (issue 28), for drawing a find as the camera exposed
/// the ground behind it: the sensor's linear signal s = clamp(signalPerRadiance · wb ⊙ L, 0, 1) (exposure time, gains,
/// f-number and sensor constant folded into one factor: photometry::signalPerLuminance in the light's units), then
/// the camera's encoding (a power law e = s^(1/γ), or the sRGB curve). cameraDisplay() is its CPU twin.
struct CameraMapping {
  double signalPerRadiance = 0;  ///< full-scale signal per unit of the light's radiance (> 0)
  Vec3 whiteBalance{1, 1, 1};    ///< the camera's white-balance gains on its R, G, B (green 1)
  bool srgb = false;             ///< the IEC 61966-2-1 curve; false: the power law of `gamma`
  double gamma = 2.2;            ///< e = s^(1/γ) (1: a linear camera)
  friend bool operator==(const CameraMapping&, const CameraMapping&) = default;
};

struct ToneMapping {
  double key = 0.18;        ///< Reinhard's a
  double logAverage = 1.0;  ///< L̄w (set by estimateToneMapping or by hand)
  double white = 1e30;      ///< L_white in scaled luminance units (1e30: eq. 3, no burn-out)
  /// Set: the finds are drawn through the camera's own mapping instead of Reinhard (the picture behind them is the
  /// camera's), and the shadow catcher's ratio is applied to the picture through the same encoding (ratio^(1/γ);
  /// sRGB: ratio^(1/2.2), its usual power-law fit, within 1 % of the curve's slope over mid-tones).
  std::optional<CameraMapping> camera;
  friend bool operator==(const ToneMapping&, const ToneMapping&) = default;
};

/// The display value (0..1, R G B) of a linear radiance through a camera mapping, as the renderer's fragment shader
/// computes it (NaN → 0; the negative part of an SH ringing clamped to 0). Pure.
[[nodiscard]] Vec3 cameraDisplay(const CameraMapping& m, const Vec3& radiance);
/// The exponent the shadow catcher's ratio is applied with to a picture of this encoding (1/γ, sRGB 1/2.2).
[[nodiscard]] double shadowRatioExponent(const std::optional<CameraMapping>& m);

struct RendererOptions {
  int shadowMapSize = 2048;
  ShadingModel shading = ShadingModel::Transfer;
  int maxBand = kMaxRenderBand;  ///< bands of sky lighting used (the scene may need fewer: leave them out)
  bool shadowCatcher = true;
  double groundExtent_m = 6.0;  ///< half-size of the shadow-catcher quad around the origin
  /// The shadow map depends on the sun's direction and the shadow casters' world poses only, not on the camera: while
  /// those stay bit-identical it is kept from the last frame instead of re-rendered (exact; what a moving camera over
  /// a still scene leaves out). false: the shadow pass runs every frame.
  bool reuseShadowMap = true;
  /// Samples per pixel of the main pass (1: none, the default; 4: 4× MSAA resolved by a blit). Clamped to the
  /// context's GL_MAX_SAMPLES; Renderer::samples() says what was used.
  int samples = 1;
};

struct RenderStats {
  std::uint64_t framesRendered = 0;
  std::uint64_t framesSkipped = 0;  ///< renderIfChanged() found nothing changed
  std::uint64_t rotationsComputed = 0;
  std::uint64_t rotationsReused = 0;
  std::uint64_t shadowPasses = 0;        ///< shadow maps rendered
  std::uint64_t shadowPassesReused = 0;  ///< frames that drew with the last frame's shadow map (reuseShadowMap)
};

using ObjectId = std::size_t;

class Renderer {
 public:
  /// Needs a current GLES 3.0 context; `width`×`height` is the framebuffer size rendered into.
  [[nodiscard]] static Result<std::unique_ptr<Renderer>> create(int width, int height, const RendererOptions& o = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads a camera frame (any PixelFormat, explicit stride; NV12's UV plane follows the Y plane at the same
  /// stride). The conversion to RGB happens in the background shader. Errors: an invalid view.
  [[nodiscard]] Status setBackground(const ImageView& frame);
  /// A flat sRGB colour (0..1) instead of a picture.
  void setBackgroundColour(const Vec3& srgb);

  /// Uploads the mesh and its transfer. Errors: a transfer band above kMaxRenderBand, a mismatched asset.
  [[nodiscard]] Result<ObjectId> addObject(const prt::PrtAsset& asset);
  void setObjectPose(ObjectId id, const Iso3& T_world_object);
  /// A hidden object is not drawn, casts no shadow and leaves the ground as the camera saw it (the marker is lost).
  void setObjectVisible(ObjectId id, bool visible);
  void setCamera(const Camera& c);
  /// Rejects (and keeps the previous light): a non-finite or zero sun direction, a negative or non-finite sun
  /// irradiance, sky channels of unequal or non-square size, non-finite sky coefficients.
  [[nodiscard]] Status setLight(const SceneLight& l);
  void setToneMapping(const ToneMapping& t);
  void setShadingModel(ShadingModel m);
  /// Bands of sky lighting used, clamped to [0, kMaxRenderBand].
  void setMaxBand(int band);
  /// RendererOptions::reuseShadowMap, per frame.
  void setReuseShadowMap(bool reuse);

  /// Draws the frame into `framebuffer` (the output's drawFramebuffer()).
  [[nodiscard]] Status render(unsigned framebuffer);
  /// Draws only when something changed since the last frame; returns whether it drew.
  [[nodiscard]] Result<bool> renderIfChanged(unsigned framebuffer);

  /// The object's per-vertex sky radiance (linear RGB, before the sun and tone mapping) as the GPU's vertex shader
  /// computes it, captured with transform feedback: compared with the CPU twin prt::shade() in the tests.
  [[nodiscard]] Result<std::vector<Vec3f>> vertexSkyRadiance(ObjectId id);
  /// The object-frame lighting the vertex shader receives (after rotation and band truncation).
  [[nodiscard]] sh::CoeffsRgb objectLighting(ObjectId id);

  [[nodiscard]] const RenderStats& stats() const { return stats_; }
  /// The samples per pixel the main pass is drawn with (RendererOptions::samples clamped to GL_MAX_SAMPLES; after the
  /// first frame, what the implementation made of it: GL_RENDERBUFFER_SAMPLES, which may be more).
  [[nodiscard]] int samples() const;

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  RenderStats stats_;
};

/// Reinhard parameters for an object: L̄w = exp(mean log(δ + Lw)) over (up to `maxVertices`, evenly strided)
/// vertices' radiance from the CPU twin (sky transfer + unshadowed sun), thesis eq. 4.7; δ = 1e-4. A scan's albedo
/// per vertex: its vertex colour, or its texture at the vertex's uv (the mip level of about a triangle's size).
[[nodiscard]] ToneMapping estimateToneMapping(const prt::PrtAsset& asset, const Iso3& T_world_object,
                                              const SceneLight& light, double key = 0.18,
                                              std::size_t maxVertices = 4096);

/// Whether the renderer draws `a` with a per-fragment albedo (texture, vertex colours, or 3-channel transfer without
/// the receiver's albedo); false for every version-1 asset (drawn exactly as before).
[[nodiscard]] bool usesSurfaceAlbedo(const prt::PrtAsset& a);

/// The sky lighting in the object frame: rotated by R_world_objectᵀ and truncated to `maxBand`.
[[nodiscard]] sh::CoeffsRgb lightingInObjectFrame(const sh::CoeffsRgb& worldSky, const Mat3& R_world_object,
                                                  int maxBand);

}  // namespace facelight::gl
