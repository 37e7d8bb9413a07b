#include "facelight/render/ray_caster.hpp"

#include <cmath>
#include <limits>

namespace facelight::prt {
namespace detail {

bool frontFacing(const mesh::Mesh& m, std::uint32_t triangle, const Vec3f& direction) {
  const Vec3f& a = m.positions[m.indices[3 * triangle]];
  const Vec3f& b = m.positions[m.indices[3 * triangle + 1]];
  const Vec3f& c = m.positions[m.indices[3 * triangle + 2]];
  return (b - a).cross(c - a).dot(direction) < 0.0f;
}

namespace {

/// Möller & Trumbore 1997, "Fast, Minimum Storage Ray/Triangle Intersection", JGT 2(1), §2, two-sided.
class BruteForceCaster final : public RayCaster {
 public:
  explicit BruteForceCaster(const mesh::Mesh& m) : mesh_(m) {}

  bool occluded(const Ray& ray) const override { return nearest(ray, true).has_value(); }
  std::optional<Hit> intersect(const Ray& ray) const override {
    auto h = nearest(ray, false);
    if (h) h->frontFace = frontFacing(mesh_, h->triangle, ray.direction);
    return h;
  }
  std::string_view backend() const override { return "brute-force"; }

 private:
  std::optional<Hit> nearest(const Ray& ray, bool any) const {
    std::optional<Hit> best;
    float tBest = ray.tFar;
    const std::size_t triangles = mesh_.triangleCount();
    for (std::size_t t = 0; t < triangles; ++t) {
      const Vec3f& a = mesh_.positions[mesh_.indices[3 * t]];
      const Vec3f e1 = mesh_.positions[mesh_.indices[3 * t + 1]] - a;
      const Vec3f e2 = mesh_.positions[mesh_.indices[3 * t + 2]] - a;
      const Vec3f pv = ray.direction.cross(e2);
      const float det = e1.dot(pv);
      if (std::fabs(det) < 1e-12f) continue;  // parallel or degenerate
      const float inv = 1.0f / det;
      const Vec3f tv = ray.origin - a;
      const float u = tv.dot(pv) * inv;
      if (u < 0.0f || u > 1.0f) continue;
      const Vec3f qv = tv.cross(e1);
      const float v = ray.direction.dot(qv) * inv;
      if (v < 0.0f || u + v > 1.0f) continue;
      const float dist = e2.dot(qv) * inv;
      if (dist <= ray.tNear || dist >= tBest) continue;
      tBest = dist;
      best = Hit{static_cast<std::uint32_t>(t), u, v, dist, false};
      if (any) return best;
    }
    return best;
  }

  mesh::Mesh mesh_;
};

}  // namespace

std::unique_ptr<RayCaster> makeBruteForceCaster(const mesh::Mesh& m) { return std::make_unique<BruteForceCaster>(m); }

}  // namespace detail

Result<std::unique_ptr<RayCaster>> makeRayCaster(const mesh::Mesh& m, RayBackend backend) {
  if (Status s = mesh::validate(m); !s) return makeError("ray caster: " + s.error().message);
  switch (backend) {
    case RayBackend::BruteForce: return detail::makeBruteForceCaster(m);
    case RayBackend::Embree: return detail::makeEmbreeCaster(m);
    case RayBackend::Best:
      if (embreeAvailable()) return detail::makeEmbreeCaster(m);
      return detail::makeBruteForceCaster(m);
  }
  return makeError("ray caster: unknown backend");
}

}  // namespace facelight::prt
