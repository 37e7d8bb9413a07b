#pragma once
// A brute-force CPU reference picture of a find (facelight-renderdemo --scan-sweep's reference; scan_sweep.cpp),
// independent of render/gl: the bake report's method (firmware/bake/report.cpp: visibility rays and the sky
// function itself, no SH anywhere) carried from vertices to the pixels of a picture, on a textured model.
//
// Per pixel, one primary ray through the pixel's centre (the renderer draws one sample per pixel; only the albedo is
// averaged over albedoSubsamples² rays across the pixel: the texture's mean over the footprint, which the renderer's
// mips stand in for) of the camera (OpenCV pinhole, gl_camera.hpp) against the mesh (prt::RayCaster: Embree, or brute
// force) and the ground plane z = 0 (|x|, |y| <= groundExtent_m, the renderer's shadow-catcher quad). A back-face hit
// is passed through (the renderer culls back faces). At an object hit p (barycentrics of its triangle; shading normal n
// the interpolated, normalised vertex normal; ρ the albedo: the texture bilinear at the interpolated uv in linear
// light, else the interpolated vertex colours, else the mesh's albedo) the radiance is, direct light only (what a
// Shadowed transfer bakes; no interreflection):
//     L_o(p) = ρ/π · ( E_sun max(n·s, 0) V(p, s)  +  ∫_{n·ω>0} L_sky(ω) V(p, ω) (n·ω) dω )
// with V the binary visibility of the mesh (two-sided; rays start at p + ε n_g, n_g the hit triangle's geometric
// normal on the side the ray came from, ε = rayOffset × the bounding radius, as prt::BakeSettings::rayOffset), and
// the sky integral by Monte Carlo over N cosine-weighted directions,
//     ∫ f(ω) (n·ω) dω ≈ (π/N) Σ_k f(ω_k),
// ω_k a Fibonacci (golden-angle) spiral on the unit disk, r_k = √((k + ½)/N), φ_k = k·golden angle (Vogel 1979),
// lifted to the hemisphere z = √(1 − r²) by Malley's method (cosine-weighted: Pharr, Jakob & Humphreys, "Physically
// Based Rendering" 3rd ed., §13.6.3), the same set for every pixel turned to n (Duff et al. 2017,
// "Building an orthonormal basis, revisited", JCGT 6(1)): deterministic, no seed, no pixel noise. The ground is not
// an occluder of the object's sky (the renderer's transfer is baked against the mesh alone). L_sky is clamped >= 0.
//
// Per-vertex variant (`vertexSky`, the per-vertex storage the measurement of scan_sweep.cpp compares): the sky
// integral E_v at each vertex (the same integrator at the vertex, along its normal, vertexSkyIrradiance()) is
// interpolated barycentrically across the hit triangle instead of traced at the pixel; the sun term stays per pixel.
//
// Ground pixels: the renderer's shadow catcher (render/gl/src/shaders.hpp kGroundFs): ratio
// (E_sun,Y cos θs V + E_sky,Y)/(E_sun,Y cos θs + E_sky,Y), luminances Y, E_sky,Y of the unoccluded sky on the
// horizontal plane (the same integrator, no visibility: the renderer ignores the ground's sky occlusion), applied to
// the background colour as ratio^(1/2.2). Background pixels: the flat background colour.
//
// Pictures: tone mapped by tonemap::applyPixel (the Reinhard operator whose GLSL twin the renderer runs) with the
// caller's uniforms, sRGB encoded, rounded to 8 bits: picture against picture.
//
// Threading: a constructed PathReference is immutable; trace() may be called from any thread. image() and
// vertexSkyIrradiance() run `threads` std::threads over rows / vertex chunks and report progress on stderr.
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "facelight/render/gl_camera.hpp"
#include "facelight/render/mesh.hpp"
#include "facelight/render/ray_caster.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/tonemap.hpp"

namespace facelight::renderdemo {

struct PathLight {
  Vec3 sunDirection{0, 0, 1};   ///< world (ENU), unit, towards the sun
  Vec3 sunIrradiance{0, 0, 0};  ///< RGB on a plane facing the sun (zero: no sun)
  /// Sky radiance towards a world direction (unit), RGB, same units as sunIrradiance per sr. Called from several
  /// threads at once: must be thread-safe (sky::Sky::radiance is: const).
  std::function<Vec3(const Vec3&)> skyRadiance;
};

struct PathReferenceOptions {
  int skySamples = 512;       ///< N cosine-weighted sky directions per pixel, >= 1
  float rayOffset = 1e-4f;    ///< ε as a fraction of the mesh's bounding radius
  bool ground = true;         ///< trace the shadow-catcher plane z = 0
  double groundExtent_m = 6;  ///< half-size of the ground quad (gl::RendererOptions::groundExtent_m)
  bool textureRepeat = true;  ///< the texture's wrap mode (mesh::TextureMips::repeat)
  int threads = 2;            ///< std::threads of image() and vertexSkyIrradiance(), >= 1
  /// image(): the albedo of an object pixel is the mean over k × k stratified primary rays across the pixel that hit
  /// the object (the texture's area average over the pixel's footprint, what the renderer's mips approximate);
  /// the light stays the centre ray's. 1: the centre's texel only.
  int albedoSubsamples = 4;
  std::string label = "path reference";  ///< the progress lines' prefix on stderr; empty: silent
};

enum class PixelKind : unsigned char { Background, Ground, Object };

struct PixelSample {
  PixelKind kind = PixelKind::Background;
  Vec3 radiance = Vec3::Zero();       ///< the object's linear RGB radiance (Object)
  double groundRatio = 1;             ///< the shadow catcher's ratio (Ground)
  double sunVisibility = 1;           ///< V(p, s) at an object or ground hit
  Vec3 skyIrradiance = Vec3::Zero();  ///< ∫ L_sky V (n·ω) dω used at an object hit (traced or interpolated)
  Vec3 irradiance = Vec3::Zero();     ///< the sky's + E_sun max(n·s, 0) V: radiance = albedo ∘ irradiance / π
  Vec3 albedo = Vec3::Zero();         ///< at the hit (image(): the pixel's mean, albedoSubsamples)
};

struct TracedImage {
  int width = 0, height = 0;
  std::vector<PixelSample> pixels;  ///< row-major, (u, v) at pixels[v·width + u]
  double cpuSeconds = 0;            ///< the threads' CPU clocks, summed
};

class PathReference {
 public:
  /// Errors: a mesh that fails mesh::validate, no sky function, skySamples or threads < 1, a textured call whose mesh
  /// has no uvs, a non-finite or zero sun direction. `texture` (may be empty: no texture) is level 0, sRGB.
  [[nodiscard]] static Result<std::unique_ptr<PathReference>> create(const mesh::Mesh& m,
                                                                     const mesh::TextureImage& texture,
                                                                     const PathLight& light,
                                                                     const PathReferenceOptions& o);

  /// One ray (world frame). `vertexSky` empty: the sky traced at the hit; else one E_v per vertex of the mesh,
  /// interpolated. Errors: a non-finite origin, a non-finite or zero direction, a vertexSky of another size.
  [[nodiscard]] Result<PixelSample> trace(const Vec3& origin, const Vec3& direction,
                                          std::span<const Vec3f> vertexSky = {}) const;
  /// Every pixel's centre of `camera` (its width × height). Errors: an empty image, focal lengths not finite and
  /// positive, a vertexSky of another size.
  [[nodiscard]] Result<TracedImage> image(const gl::Camera& camera, std::span<const Vec3f> vertexSky = {}) const;
  /// E_v = ∫ L_sky V (n_v·ω) dω at each vertex (origin p_v + ε n_v), the same directions turned to n_v.
  [[nodiscard]] std::vector<Vec3f> vertexSkyIrradiance() const;
  /// The ground's unoccluded sky irradiance luminance E_sky,Y (the shadow catcher's).
  [[nodiscard]] double groundSkyLuminance() const { return groundSkyY_; }
  [[nodiscard]] std::size_t vertexCount() const { return mesh_.vertexCount(); }
  [[nodiscard]] const PathReferenceOptions& options() const { return options_; }

 private:
  PathReference() = default;
  [[nodiscard]] PixelSample sample(const Vec3f& origin, const Vec3f& direction, std::span<const Vec3f> vertexSky) const;
  [[nodiscard]] Status checkVertexSky(std::span<const Vec3f> vertexSky) const;
  [[nodiscard]] Vec3 skyIntegral(const Vec3f& origin, const Vec3f& normal) const;
  [[nodiscard]] Vec3f albedoAt(std::uint32_t triangle, float u, float v) const;
  /// The nearest front-facing hit (back faces passed through, as the renderer culls them).
  [[nodiscard]] std::optional<prt::Hit> primaryHit(const Vec3f& origin, const Vec3f& direction) const;

  mesh::Mesh mesh_;
  mesh::TextureImage texture_;
  PathLight light_;
  PathReferenceOptions options_;
  std::unique_ptr<prt::RayCaster> caster_;
  std::vector<Vec3f> hemisphere_;  // cosine-weighted, local frame (z = the normal)
  float offset_ = 0;               // metres
  double groundSkyY_ = 0;
};

/// The 8-bit RGB picture (CV_8UC3, R G B) of a traced image: object pixels tone mapped with `tone` (sRGB on), the
/// ground the background × ratio^(1/2.2), the rest the background (`backgroundSrgb`, 0..1).
[[nodiscard]] cv::Mat toPicture(const TracedImage& img, const tonemap::ReinhardUniforms& tone,
                                const Vec3& backgroundSrgb);

}  // namespace facelight::renderdemo
