#pragma once
// Simplification to a triangle budget (meshoptimizer's quadric edge collapse, Debian's 0.18) and the geometric
// error of the result against its source.
//
// UV seams: 0.18 has no attribute-aware variant (meshopt_simplifyWithAttributes came in 0.20). The mesh keeps a
// seam as split vertices (same position, own uv); meshopt_simplify classifies those as seam vertices and moves
// them only along their seam, both sides together, so the seam stays closed and no triangle spans it. The open
// border (a scan's open bottom, holes) is locked (meshopt_SimplifyLockBorder) unless `lockBorder` is off.
// Vertices that stay keep their attributes (position, normal, uv, colour) exactly: meshopt only removes vertices.
#include <algorithm>
#include <cstdint>

#include "facelight/render/mesh.hpp"

namespace facelight::mesh {

struct SimplifyOptions {
  std::size_t targetTriangles = 100000;
  bool lockBorder = true;
  float maxRelativeError = 1.0f;  ///< meshopt's target_error (relative to the mesh's extent); 1 = the budget decides
};

struct SimplifyResult {
  Mesh mesh;  ///< vertices compacted and ordered for the GPU's vertex cache and fetch
  std::size_t sourceTriangles = 0;
  bool reachedTarget = false;
  double errorRelative = 0;  ///< meshopt's result_error (relative to meshopt_simplifyScale)
  double errorMetres = 0;    ///< the same in metres (× meshopt_simplifyScale)
};

/// The meshoptimizer this was built with: MESHOPTIMIZER_VERSION (180 = 0.18).
[[nodiscard]] int meshoptimizerVersion();

/// A mesh at or under the budget is returned unchanged (but reordered). Fails on an invalid mesh or a zero budget.
[[nodiscard]] Result<SimplifyResult> simplify(const Mesh& m, const SimplifyOptions& o);

/// Sampled one-sided surface distance: `samples` points drawn area-uniformly (seeded) on `from`, each's distance to
/// the nearest point of `to` (exact point–triangle distance through a uniform grid). Metres.
struct SurfaceDistance {
  double max = 0;
  double mean = 0;
  double rms = 0;
  double p99 = 0;
  std::size_t samples = 0;
};
[[nodiscard]] SurfaceDistance sampledDistance(const Mesh& from, const Mesh& to, std::size_t samples,
                                              std::uint64_t seed = 1);

/// Both ways; the Hausdorff estimate is the larger maximum.
struct HausdorffEstimate {
  SurfaceDistance sourceToResult;
  SurfaceDistance resultToSource;
  [[nodiscard]] double hausdorff() const { return std::max(sourceToResult.max, resultToSource.max); }
};
[[nodiscard]] HausdorffEstimate hausdorff(const Mesh& source, const Mesh& result, std::size_t samples,
                                          std::uint64_t seed = 1);

/// The closest point of triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5).
[[nodiscard]] Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

}  // namespace facelight::mesh
