#include "facelight/render/simplify.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

namespace facelight::mesh {

int meshoptimizerVersion() { return MESHOPTIMIZER_VERSION; }

Result<SimplifyResult> simplify(const Mesh& m, const SimplifyOptions& o) {
  if (Status s = validate(m); !s) return makeError("simplify: " + s.error().message);
  if (o.targetTriangles == 0) return makeError("simplify: a budget of 0 triangles");
  SimplifyResult r;
  r.sourceTriangles = m.triangleCount();
  std::vector<std::uint32_t> idx(m.indices.size());
  const float* pos = m.positions.front().data();
  if (m.triangleCount() <= o.targetTriangles) {
    idx = m.indices;
    r.reachedTarget = true;
  } else {
    float err = 0;
    const std::size_t n = meshopt_simplify(idx.data(), m.indices.data(), m.indices.size(), pos, m.vertexCount(),
                                           sizeof(Vec3f), 3 * o.targetTriangles, o.maxRelativeError,
                                           o.lockBorder ? static_cast<unsigned>(meshopt_SimplifyLockBorder) : 0u, &err);
    idx.resize(n);
    r.errorRelative = err;
    r.errorMetres = static_cast<double>(err) * meshopt_simplifyScale(pos, m.vertexCount(), sizeof(Vec3f));
    r.reachedTarget = n / 3 <= o.targetTriangles;
  }
  if (idx.empty())
    return makeError("simplify: nothing left of the mesh (budget " + std::to_string(o.targetTriangles) + ")");
  // For the GPU: triangle order for the post-transform cache, then vertices in first-use order (unused ones out).
  meshopt_optimizeVertexCache(idx.data(), idx.data(), idx.size(), m.vertexCount());
  std::vector<std::uint32_t> remap(m.vertexCount());
  const std::size_t vn = meshopt_optimizeVertexFetchRemap(remap.data(), idx.data(), idx.size(), m.vertexCount());
  Mesh& out = r.mesh;
  out.name = m.name;
  out.albedo = m.albedo;
  out.indices.resize(idx.size());
  meshopt_remapIndexBuffer(out.indices.data(), idx.data(), idx.size(), remap.data());
  auto pick = [&](const auto& src, auto& dst) {
    if (src.empty()) return;
    dst.resize(vn);
    for (std::size_t i = 0; i < remap.size(); ++i)
      if (remap[i] != ~0u) dst[remap[i]] = src[i];
  };
  pick(m.positions, out.positions);
  pick(m.normals, out.normals);
  pick(m.uvs, out.uvs);
  pick(m.colours, out.colours);
  return r;
}

Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

namespace {

/// Triangles of a mesh bucketed in a sparse uniform grid (cell ≈ 2 mean edge lengths).
class TriangleGrid {
 public:
  explicit TriangleGrid(const Mesh& m) : m_(m) {
    const Bounds b = bounds(m);
    lo_ = b.min;
    double area = 0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) area += 0.5 * tri(t, 1).cross(tri(t, 2)).norm();
    const double edge = std::sqrt(2.0 * area / std::max<std::size_t>(m.triangleCount(), 1));
    cell_ = static_cast<float>(std::max(2.0 * edge, 1e-3 * static_cast<double>((b.max - b.min).norm()) + 1e-9));
    const Vec3f ext = b.max - b.min;
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, static_cast<int>(ext[k] / cell_) + 1);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs;
    pairs.reserve(m.triangleCount() * 2);
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
      const Vec3f& a = m.positions[m.indices[3 * t]];
      const Vec3f& bb = m.positions[m.indices[3 * t + 1]];
      const Vec3f& c = m.positions[m.indices[3 * t + 2]];
      const auto lo = cellOf(a.cwiseMin(bb).cwiseMin(c)), hi = cellOf(a.cwiseMax(bb).cwiseMax(c));
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) pairs.emplace_back(key(x, y, z), static_cast<std::uint32_t>(t));
    }
    std::sort(pairs.begin(), pairs.end());
    tris_.resize(pairs.size());
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      tris_[i] = pairs[i].second;
      auto& range = cells_[pairs[i].first];
      if (range.second == 0) range.first = static_cast<std::uint32_t>(i);
      range.second = static_cast<std::uint32_t>(i + 1);
    }
  }

  /// Distance from p to the nearest triangle.
  [[nodiscard]] double distance(const Vec3f& p) const {
    const auto c = cellOf(p);
    double best2 = std::numeric_limits<double>::infinity();
    const int maxRing = std::max({n_[0], n_[1], n_[2]}) + 1;
    for (int r = 0; r <= maxRing; ++r) {
      for (int z = c[2] - r; z <= c[2] + r; ++z) {
        if (z < 0 || z >= n_[2]) continue;
        for (int y = c[1] - r; y <= c[1] + r; ++y) {
          if (y < 0 || y >= n_[1]) continue;
          for (int x = c[0] - r; x <= c[0] + r; ++x) {
            if (x < 0 || x >= n_[0]) continue;
            if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r) continue;  // shell only
            const auto it = cells_.find(key(x, y, z));
            if (it == cells_.end()) continue;
            for (std::uint32_t i = it->second.first; i < it->second.second; ++i) {
              const std::size_t t = tris_[i];
              const Vec3f q =
                  closestPointOnTriangle(p, m_.positions[m_.indices[3 * t]], m_.positions[m_.indices[3 * t + 1]],
                                         m_.positions[m_.indices[3 * t + 2]]);
              best2 = std::min(best2, static_cast<double>((q - p).squaredNorm()));
            }
          }
        }
      }
      // Every cell beyond ring r is at least r cells from p's cell, so at least r·cell from p.
      const double reach = static_cast<double>(r) * cell_;
      if (best2 <= reach * reach) break;
    }
    return std::sqrt(best2);
  }

 private:
  [[nodiscard]] Vec3f tri(std::size_t t, int k) const {
    return m_.positions[m_.indices[3 * t + static_cast<std::size_t>(k)]] - m_.positions[m_.indices[3 * t]];
  }
  [[nodiscard]] std::array<int, 3> cellOf(const Vec3f& p) const {
    std::array<int, 3> c{};
    for (int k = 0; k < 3; ++k)
      c[static_cast<std::size_t>(k)] = std::clamp(static_cast<int>(std::floor((p[k] - lo_[k]) / cell_)), 0, n_[k] - 1);
    return c;
  }
  [[nodiscard]] static std::uint64_t key(int x, int y, int z) {
    return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
           static_cast<std::uint64_t>(z);
  }
  const Mesh& m_;
  Vec3f lo_;
  float cell_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<std::uint32_t> tris_;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;
};

}  // namespace

SurfaceDistance sampledDistance(const Mesh& from, const Mesh& to, std::size_t samples, std::uint64_t seed) {
  SurfaceDistance d;
  if (from.triangleCount() == 0 || to.triangleCount() == 0 || samples == 0) return d;
  std::vector<double> cdf(from.triangleCount());
  double acc = 0;
  for (std::size_t t = 0; t < from.triangleCount(); ++t) {
    const Vec3f& a = from.positions[from.indices[3 * t]];
    acc += 0.5 *
           static_cast<double>(
               (from.positions[from.indices[3 * t + 1]] - a).cross(from.positions[from.indices[3 * t + 2]] - a).norm());
    cdf[t] = acc;
  }
  const TriangleGrid grid(to);
  std::mt19937_64 rng(seed);
  auto u01 = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<double> all;
  all.reserve(samples);
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < samples; ++i) {
    const double pick = u01() * acc;
    const std::size_t t = std::min<std::size_t>(
        static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin()), cdf.size() - 1);
    double s = u01(), r = u01();
    if (s + r > 1) {
      s = 1 - s;
      r = 1 - r;
    }
    const Vec3f& a = from.positions[from.indices[3 * t]];
    const Vec3f p = a + static_cast<float>(s) * (from.positions[from.indices[3 * t + 1]] - a) +
                    static_cast<float>(r) * (from.positions[from.indices[3 * t + 2]] - a);
    const double dist = grid.distance(p);
    all.push_back(dist);
    sum += dist;
    sum2 += dist * dist;
  }
  d.samples = samples;
  d.mean = sum / static_cast<double>(samples);
  d.rms = std::sqrt(sum2 / static_cast<double>(samples));
  std::sort(all.begin(), all.end());
  d.max = all.back();
  d.p99 = all[std::min(all.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(all.size())))];
  return d;
}

HausdorffEstimate hausdorff(const Mesh& source, const Mesh& result, std::size_t samples, std::uint64_t seed) {
  return {sampledDistance(source, result, samples, seed), sampledDistance(result, source, samples, seed + 1)};
}

}  // namespace facelight::mesh
