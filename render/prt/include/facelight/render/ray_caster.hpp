#pragma once
// Ray casting against a static triangle mesh, for transfer baking (visibility V_p(s) and the hit point q(p, s) of
// the interreflection integral; numerics.md §2). Two backends behind one interface: Embree 3 (fast, the default when
// the build found it) and a brute-force Möller–Trumbore loop (portable, the oracle Embree is tested against).
//
// Thread safety: a constructed caster is immutable; occluded() and intersect() may be called from any number of
// threads at once (Embree guarantees this for a committed scene).
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>

#include "facelight/render/mesh.hpp"

namespace facelight::prt {

struct Ray {
  Vec3f origin;
  Vec3f direction;  ///< unit
  float tNear = 0;  ///< metres along direction
  float tFar = std::numeric_limits<float>::infinity();
};

struct Hit {
  std::uint32_t triangle = 0;  ///< index of the triangle (indices[3t..3t+2])
  float u = 0, v = 0;          ///< barycentrics: q = (1−u−v)·a + u·b + v·c
  float t = 0;                 ///< metres along the ray
  bool frontFace = false;      ///< the ray hit the triangle's counter-clockwise (outside) side
};

enum class RayBackend { Best, Embree, BruteForce };

class RayCaster {
 public:
  virtual ~RayCaster() = default;
  /// True when any triangle is hit in (tNear, tFar), either side (a closed wall shadows both ways).
  [[nodiscard]] virtual bool occluded(const Ray& ray) const = 0;
  /// The nearest hit in (tNear, tFar), either side.
  [[nodiscard]] virtual std::optional<Hit> intersect(const Ray& ray) const = 0;
  [[nodiscard]] virtual std::string_view backend() const = 0;
};

/// True when this build has the Embree backend.
[[nodiscard]] bool embreeAvailable();

/// Builds a caster over `m` (which must pass mesh::validate). RayBackend::Best is Embree when available, else brute
/// force; asking for Embree in a build without it is an error that says how to get it.
[[nodiscard]] Result<std::unique_ptr<RayCaster>> makeRayCaster(const mesh::Mesh& m,
                                                               RayBackend backend = RayBackend::Best);

namespace detail {
[[nodiscard]] std::unique_ptr<RayCaster> makeBruteForceCaster(const mesh::Mesh& m);
[[nodiscard]] Result<std::unique_ptr<RayCaster>> makeEmbreeCaster(const mesh::Mesh& m);  ///< error when absent
/// Whether the triangle's geometric normal (b−a)×(c−a) faces against `direction`.
[[nodiscard]] bool frontFacing(const mesh::Mesh& m, std::uint32_t triangle, const Vec3f& direction);
}  // namespace detail

}  // namespace facelight::prt
