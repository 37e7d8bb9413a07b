#include "facelight/render/procedural.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace facelight::mesh {
namespace {

constexpr float kPiF = static_cast<float>(kPi);

/// A flat quad a-b-c-d (counter-clockwise seen from the front) as 4 split vertices with the face normal.
void addQuad(Mesh& m, const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d) {
  Vec3f n = (b - a).cross(c - a) + (c - a).cross(d - a);
  const float len = n.norm();
  if (len < 1e-20f) return;  // degenerate face: nothing to shade
  n /= len;
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  for (const Vec3f* p : {&a, &b, &c, &d}) {
    m.positions.push_back(*p);
    m.normals.push_back(n);
  }
  for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(base + i);
}

}  // namespace

Mesh hexahedron(const std::array<Vec3f, 8>& c) {
  Mesh m;
  m.name = "hexahedron";
  addQuad(m, c[3], c[2], c[1], c[0]);  // bottom, seen from below
  addQuad(m, c[4], c[5], c[6], c[7]);  // top
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    addQuad(m, c[i], c[j], c[j + 4], c[i + 4]);
  }
  return m;
}

Mesh box(const Vec3f& lo, const Vec3f& hi) {
  Mesh m = hexahedron({Vec3f(lo.x(), lo.y(), lo.z()), Vec3f(hi.x(), lo.y(), lo.z()), Vec3f(hi.x(), hi.y(), lo.z()),
                       Vec3f(lo.x(), hi.y(), lo.z()), Vec3f(lo.x(), lo.y(), hi.z()), Vec3f(hi.x(), lo.y(), hi.z()),
                       Vec3f(hi.x(), hi.y(), hi.z()), Vec3f(lo.x(), hi.y(), hi.z())});
  m.name = "box";
  return m;
}

Mesh groundGrid(float x0, float x1, float y0, float y1, float z, int n) {
  Mesh m;
  m.name = "ground";
  n = std::max(n, 1);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.positions.emplace_back(x0 + (x1 - x0) * static_cast<float>(i) / static_cast<float>(n),
                               y0 + (y1 - y0) * static_cast<float>(j) / static_cast<float>(n), z);
      m.normals.emplace_back(0, 0, 1);
    }
  }
  const auto row = static_cast<std::uint32_t>(n + 1);
  for (std::uint32_t j = 0; j < static_cast<std::uint32_t>(n); ++j) {
    for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(n); ++i) {
      const std::uint32_t a = j * row + i;
      for (std::uint32_t k : {a, a + 1, a + row + 1, a, a + row + 1, a + row}) m.indices.push_back(k);
    }
  }
  return m;
}

Mesh wallQuad(float x, float y0, float y1, float z0, float z1) {
  Mesh m;
  m.name = "wall";
  addQuad(m, Vec3f(x, y1, z0), Vec3f(x, y0, z0), Vec3f(x, y0, z1), Vec3f(x, y1, z1));
  return m;
}

Mesh cylinderTube(float r, float z0, float z1, int segments) {
  Mesh m;
  m.name = "tube";
  segments = std::max(segments, 3);
  for (int i = 0; i < segments; ++i) {
    const float a = 2.0f * kPiF * static_cast<float>(i) / static_cast<float>(segments);
    const Vec3f radial(std::cos(a), std::sin(a), 0);
    m.positions.emplace_back(r * radial.x(), r * radial.y(), z0);
    m.positions.emplace_back(r * radial.x(), r * radial.y(), z1);
    m.normals.push_back(-radial);
    m.normals.push_back(-radial);
  }
  const auto s = static_cast<std::uint32_t>(segments);
  for (std::uint32_t i = 0; i < s; ++i) {
    const std::uint32_t a = 2 * i, b = 2 * ((i + 1) % s);
    // seen from inside (the axis), counter-clockwise
    for (std::uint32_t k : {a, a + 1, b + 1, a, b + 1, b}) m.indices.push_back(k);
  }
  return m;
}

Mesh columnDrum(const ColumnDrumParams& p) {
  Mesh m;
  m.name = "column_drum";
  m.albedo = Vec3f(0.72f, 0.68f, 0.60f);  // weathered limestone
  const int n = std::max(p.flutes, 1) * std::max(p.segmentsPerFlute, 2);
  const int rings = std::max(p.rings, 1);
  // Fluted profile: each flute a circular-ish groove, r(φ) = R − d·sin(π·frac(φ·flutes/2π)).
  auto radiusAt = [&](int i) {
    const float f = static_cast<float>(i % p.segmentsPerFlute) / static_cast<float>(p.segmentsPerFlute);
    return p.radius - p.fluteDepth * std::sin(kPiF * f);
  };
  Mesh side;
  for (int k = 0; k <= rings; ++k) {
    const float z = p.height * static_cast<float>(k) / static_cast<float>(rings);
    for (int i = 0; i < n; ++i) {
      const float a = 2.0f * kPiF * static_cast<float>(i) / static_cast<float>(n);
      side.positions.emplace_back(radiusAt(i) * std::cos(a), radiusAt(i) * std::sin(a), z);
    }
  }
  const auto un = static_cast<std::uint32_t>(n);
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(rings); ++k) {
    for (std::uint32_t i = 0; i < un; ++i) {
      const std::uint32_t a = k * un + i, b = k * un + (i + 1) % un;
      for (std::uint32_t v : {a, b, b + un, a, b + un, a + un}) side.indices.push_back(v);
    }
  }
  computeVertexNormals(side);
  append(m, side);
  // Caps: fans with their own vertices (hard edge at the rim).
  for (int cap = 0; cap < 2; ++cap) {
    const float z = cap == 0 ? 0.0f : p.height;
    const Vec3f normal(0, 0, cap == 0 ? -1.0f : 1.0f);
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    m.positions.emplace_back(0, 0, z);
    m.normals.push_back(normal);
    for (int i = 0; i < n; ++i) {
      m.positions.push_back(
          Vec3f(side.positions[static_cast<std::size_t>(i)].x(), side.positions[static_cast<std::size_t>(i)].y(), z));
      m.normals.push_back(normal);
    }
    for (std::uint32_t i = 0; i < un; ++i) {
      const std::uint32_t a = base + 1 + i, b = base + 1 + (i + 1) % un;
      if (cap == 0) {
        for (std::uint32_t v : {base, b, a}) m.indices.push_back(v);
      } else {
        for (std::uint32_t v : {base, a, b}) m.indices.push_back(v);
      }
    }
  }
  return m;
}

Mesh arch(const ArchParams& p) {
  Mesh m;
  m.name = "arch";
  m.albedo = Vec3f(0.70f, 0.58f, 0.45f);  // sandstone
  const float halfDepth = 0.5f * p.depth;
  const float rIn = 0.5f * p.span;
  const float rOut = rIn + p.ringThickness;
  // Piers.
  append(m, box(Vec3f(-rIn - p.pierWidth, -halfDepth, 0), Vec3f(-rIn, halfDepth, p.pierHeight)));
  append(m, box(Vec3f(rIn, -halfDepth, 0), Vec3f(rIn + p.pierWidth, halfDepth, p.pierHeight)));
  // Voussoirs: wedges of the semicircle, centred at (0, pierHeight), with a small joint between them.
  const int n = std::max(p.voussoirs, 1);
  const float dA = kPiF / static_cast<float>(n);
  const float jointAngle = p.joint / rIn;
  for (int i = 0; i < n; ++i) {
    const float a0 = kPiF - (static_cast<float>(i) * dA + 0.5f * jointAngle);
    const float a1 = kPiF - (static_cast<float>(i + 1) * dA - 0.5f * jointAngle);
    auto pt = [&](float r, float a, float y) { return Vec3f(r * std::cos(a), y, p.pierHeight + r * std::sin(a)); };
    // The wedge's two end faces are the y = ∓d/2 sides (hexahedron()'s "bottom" and "top", stacked along +y).
    std::array<Vec3f, 8> c = {pt(rIn, a0, -halfDepth),  pt(rIn, a1, -halfDepth), pt(rOut, a1, -halfDepth),
                              pt(rOut, a0, -halfDepth), pt(rIn, a0, halfDepth),  pt(rIn, a1, halfDepth),
                              pt(rOut, a1, halfDepth),  pt(rOut, a0, halfDepth)};
    // That corner order runs clockwise seen from +y; hexahedron() wants counter-clockwise: reverse both faces.
    std::swap(c[1], c[3]);
    std::swap(c[5], c[7]);
    Mesh w = hexahedron(c);
    append(m, w);
  }
  return m;
}

Mesh wallStretch(const WallParams& p) {
  Mesh m;
  m.name = "wall_stretch";
  m.albedo = Vec3f(0.62f, 0.57f, 0.50f);
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int courses = std::max(p.courses, 1);
  const float courseH = p.height / static_cast<float>(courses);
  const float x0 = -0.5f * p.length, x1 = 0.5f * p.length;
  const float hy = 0.5f * p.thickness;
  for (int k = 0; k < courses; ++k) {
    const float z0 = static_cast<float>(k) * courseH, z1 = z0 + courseH - p.joint;
    // A ruined top: upper courses end early at a (seeded) random point, stepping down towards +x.
    const float frac = courses == 1 ? 0.0f : static_cast<float>(k) / static_cast<float>(courses - 1);
    const float end = x1 - p.ruin * frac * p.length * (0.35f + 0.15f * u(rng));
    float x = x0 - (k % 2 == 1 ? 0.5f * p.blockLength : 0.0f);
    while (x < end - 1e-3f) {
      const float len = p.blockLength * (1.0f + 0.25f * u(rng));
      const float bx0 = std::max(x, x0), bx1 = std::min(x + len, end) - p.joint;
      x += len;
      if (bx1 - bx0 < 0.1f * p.blockLength) continue;
      auto j = [&] { return p.jitter * u(rng); };
      const float yf = -hy + 0.5f * j(), yb = hy + 0.5f * j();
      const float zt = z1 + 0.5f * j();
      // Slightly irregular top and faces; the bottom stays flat on the course below.
      std::array<Vec3f, 8> c = {Vec3f(bx0, yf, z0),
                                Vec3f(bx1, yf, z0),
                                Vec3f(bx1, yb, z0),
                                Vec3f(bx0, yb, z0),
                                Vec3f(bx0, yf + 0.3f * j(), zt + 0.3f * j()),
                                Vec3f(bx1, yf + 0.3f * j(), zt + 0.3f * j()),
                                Vec3f(bx1, yb + 0.3f * j(), zt + 0.3f * j()),
                                Vec3f(bx0, yb + 0.3f * j(), zt + 0.3f * j())};
      append(m, hexahedron(c));
    }
  }
  return m;
}

Mesh greyCard(float size_m, float thickness_m, float albedo) {
  constexpr float kMin = 1e-4f;
  const float h = 0.5f * std::max(size_m, kMin), t = std::max(thickness_m, kMin);
  Mesh m;
  const std::array<Vec3f, 4> lo = {Vec3f(-h, -h, 0), Vec3f(h, -h, 0), Vec3f(h, h, 0), Vec3f(-h, h, 0)};
  addQuad(m, lo[3], lo[2], lo[1], lo[0]);  // the bottom, seen from below
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t j = (i + 1) % 4;
    addQuad(m, lo[i], lo[j], lo[j] + Vec3f(0, 0, t), lo[i] + Vec3f(0, 0, t));
  }
  append(m, groundGrid(-h, h, -h, h, t, 4));  // the top
  m.name = "grey_card";
  m.albedo = Vec3f::Constant(std::clamp(albedo, 0.0f, 1.0f));
  return m;
}

}  // namespace facelight::mesh
