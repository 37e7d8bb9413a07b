#pragma once
// Per-vertex diffuse transfer vectors (precomputed radiance transfer; Sloan, Kautz & Snyder 2002, §4–5; thesis
// ch. 4 eqs. 4.4–4.6 and Algorithm 1; numerics.md §2). With incident radiance L(s) = Σ_i L_i Y_i(s) in the model
// frame, a diffuse vertex p of albedo ρ leaves
//     L_o(p) = Σ_i L_i T_i(p)                                                         (SKS 2002 eq. 5)
// with, for the three kinds:
//   Unshadowed      T_i = (1/π) ∫ max(n·s, 0) Y_i(s) ds               (the cosine lobe turned to n)
//   Shadowed        T_i = (1/π) ∫ V_p(s) max(n·s, 0) Y_i(s) ds        (V_p binary visibility, ray cast)
//   Interreflected  T^0 = ρ·T_shadowed,
//                   T^(b+1)(p) = T^0(p) + (ρ/π) ∫ (1 − V_p(s)) T^b(q(p, s)) max(n·s, 0) ds   (SKS 2002 §5)
//                   where q is the nearest front-facing hit (a back-face hit blocks but carries no light) and
//                   T^b(q) is interpolated barycentrically from its triangle's vertices.
// Unshadowed and Shadowed store ONE channel without the albedo (L_o,c = ρ_c Σ T_i L_c,i at shading time);
// Interreflected depends on the albedo, so it stores THREE channels with ρ_c included (L_o,c = Σ T_c,i L_c,i).
//
// Integration: the thesis's Monte-Carlo estimator (eq. 4.4, weight 4π/N) over a jittered √N × √N grid in
// (z = cos θ, φ) (stratified; numerics.md §1.3), with ONE seeded set of directions shared by every vertex (Green
// 2003) so each basis value is evaluated once per direction. The seed makes a bake bit-reproducible.
// Shadow rays start at p + ε·n, ε = rayOffset × bounding radius (numerics.md §2 "shadow acne").
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/ray_caster.hpp"

namespace facelight::prt {

enum class TransferKind : std::uint8_t { Unshadowed = 0, Shadowed = 1, Interreflected = 2 };
[[nodiscard]] std::string_view toString(TransferKind k);
[[nodiscard]] Result<TransferKind> transferKindFromString(std::string_view s);

inline constexpr int kMaxTransferBand = 15;  ///< (15+1)² = 256 coefficients per channel

struct BakeSettings {
  TransferKind kind = TransferKind::Shadowed;
  int maxBand = 2;          ///< bands 0..maxBand, (maxBand+1)² coefficients
  int samples = 1024;       ///< directions over the whole sphere; rounded down to a square (the strata grid)
  std::uint64_t seed = 1;   ///< of the jitter
  int bounces = 1;          ///< interreflection bounces (Interreflected only), >= 1
  float rayOffset = 1e-4f;  ///< shadow-ray origin offset along n, fraction of the mesh's bounding radius
  /// Interreflected only: the albedo of each vertex for the bounces (a scan's texture sampled at its uvs); empty:
  /// the mesh's vertex colours where it has them, else its uniform albedo.
  std::vector<Vec3f> vertexAlbedo{};
  /// Interreflected only: leave the receiving vertex's own albedo out of the stored coefficients (the renderer
  /// multiplies the albedo it samples there: texture, vertex colour); the bounced light keeps its albedo.
  bool excludeReceiverAlbedo = false;
};
/// Rejects maxBand outside [0, kMaxTransferBand], fewer than 4 samples, bounces < 1 for Interreflected, a
/// non-finite or negative offset, a vertex albedo outside [0, 1].
[[nodiscard]] Status validate(const BakeSettings& s);

struct TransferSet {
  TransferKind kind = TransferKind::Unshadowed;
  int maxBand = 0;
  int channels = 1;           ///< 1: albedo not included; 3: R, G, B with the albedo included
  std::uint32_t samples = 0;  ///< directions actually used (a square)
  std::uint64_t seed = 0;
  int bounces = 0;
  /// 3 channels: the receiving vertex's albedo is in the coefficients (true: v1 assets, the procedural models) or
  /// left to the renderer, which multiplies the albedo it samples (false: v2 scans; the bounces keep theirs).
  bool receiverAlbedoIncluded = true;
  std::size_t vertexCount = 0;
  std::vector<float> coeffs;  ///< [vertex][channel][coefficient]

  [[nodiscard]] int coeffCount() const { return shCount(maxBand); }
  [[nodiscard]] std::span<const float> at(std::size_t vertex, int channel) const {
    return {coeffs.data() + (vertex * static_cast<std::size_t>(channels) + static_cast<std::size_t>(channel)) *
                                static_cast<std::size_t>(coeffCount()),
            static_cast<std::size_t>(coeffCount())};
  }
  [[nodiscard]] std::span<float> at(std::size_t vertex, int channel) {
    return {coeffs.data() + (vertex * static_cast<std::size_t>(channels) + static_cast<std::size_t>(channel)) *
                                static_cast<std::size_t>(coeffCount()),
            static_cast<std::size_t>(coeffCount())};
  }
};

/// Seeded jittered-stratified directions on the sphere with their SH basis values.
class SphereSamples {
 public:
  SphereSamples(int samples, int maxBand, std::uint64_t seed);
  [[nodiscard]] std::size_t size() const { return directions_.size(); }
  [[nodiscard]] const Vec3f& direction(std::size_t i) const { return directions_[i]; }
  [[nodiscard]] std::span<const float> basis(std::size_t i) const {
    return {basis_.data() + i * static_cast<std::size_t>(count_), static_cast<std::size_t>(count_)};
  }
  [[nodiscard]] int maxBand() const { return maxBand_; }
  [[nodiscard]] double weight() const { return 4.0 * kPi / static_cast<double>(size()); }  ///< sr per sample

 private:
  int maxBand_;
  int count_;
  std::vector<Vec3f> directions_;
  std::vector<float> basis_;
};

/// The baking state for one mesh. Passes run over vertex ranges, so a caller may split a pass across threads
/// (disjoint ranges write disjoint rows; the result does not depend on the split). Pure: no threads, no I/O.
///   pass 0: direct transfer (unshadowed or shadowed); passes 1..bounces: interreflection (Interreflected only),
///   each reads the complete result of the pass before: call endPass() between passes.
class TransferBaker {
 public:
  static Result<std::unique_ptr<TransferBaker>> create(const mesh::Mesh& m, const BakeSettings& s,
                                                       RayBackend backend = RayBackend::Best);
  [[nodiscard]] int passes() const;
  [[nodiscard]] std::size_t vertexCount() const { return mesh_.vertexCount(); }
  /// Runs pass `pass` for vertices [first, last). Returns the number of rays cast.
  std::uint64_t run(int pass, std::size_t first, std::size_t last);
  /// Completes pass `pass` (makes its result the input of the next).
  void endPass(int pass);
  /// The finished transfer (after the last endPass()).
  [[nodiscard]] TransferSet result() const;
  [[nodiscard]] std::string_view backend() const { return caster_->backend(); }
  [[nodiscard]] const SphereSamples& samples() const { return samples_; }

 private:
  TransferBaker(const mesh::Mesh& m, const BakeSettings& s, std::unique_ptr<RayCaster> caster);
  std::uint64_t runDirect(std::size_t first, std::size_t last);
  std::uint64_t runBounce(std::size_t first, std::size_t last);

  mesh::Mesh mesh_;
  BakeSettings settings_;
  std::unique_ptr<RayCaster> caster_;
  SphereSamples samples_;
  float offset_;               // metres
  std::vector<float> direct_;  // 1 channel, no albedo
  std::vector<float> prev_;    // 3 channels, albedo included (interreflection)
  std::vector<float> next_;
  std::vector<float> excluded_;  // 3 channels without the receiver's albedo (excludeReceiverAlbedo)
  [[nodiscard]] float albedoAt(std::size_t v, std::size_t ch) const;
};

/// Progress callback: (vertices done over all passes, total).
using BakeProgress = std::function<void(std::size_t done, std::size_t total)>;

/// Single-threaded convenience: runs every pass. `progress` (may be empty) is called after every chunk.
[[nodiscard]] Result<TransferSet> bakeTransfer(const mesh::Mesh& m, const BakeSettings& s,
                                               const BakeProgress& progress = {},
                                               RayBackend backend = RayBackend::Best);

/// Outgoing radiance of vertex v for lighting coefficients `light[c]` (model frame, radiance, (L+1)² each,
/// L >= the transfer's band: extra light bands are ignored, missing ones count as 0). The CPU twin of the
/// renderer's vertex shader. `albedo` (the vertex's: uniform, vertex colour or texel) is used for 1-channel
/// transfer and for 3-channel transfer without the receiver's albedo.
[[nodiscard]] Vec3 shade(const TransferSet& t, std::size_t vertex, const std::array<std::vector<double>, 3>& light,
                         const Vec3f& albedo);

}  // namespace facelight::prt
