#include "facelight/render/mesh.hpp"

#include <cmath>
#include <cstring>
#include <string>

namespace facelight::mesh {

Status validate(const Mesh& m) {
  const std::string who = "mesh '" + m.name + "': ";
  if (m.indices.empty()) return makeError(who + "has no triangles");
  if (m.indices.size() % 3 != 0)
    return makeError(who + "index count " + std::to_string(m.indices.size()) + " is not a multiple of 3");
  if (m.normals.size() != m.positions.size())
    return makeError(who + std::to_string(m.normals.size()) + " normals for " + std::to_string(m.positions.size()) +
                     " positions");
  for (std::size_t i = 0; i < m.indices.size(); ++i) {
    if (m.indices[i] >= m.positions.size())
      return makeError(who + "index " + std::to_string(i) + " = " + std::to_string(m.indices[i]) +
                       " is out of range (" + std::to_string(m.positions.size()) + " vertices)");
  }
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    if (!m.positions[i].allFinite()) return makeError(who + "position " + std::to_string(i) + " is not finite");
    const float n = m.normals[i].norm();
    if (!std::isfinite(n) || std::fabs(n - 1.0f) > 1e-3f)
      return makeError(who + "normal " + std::to_string(i) + " has length " + std::to_string(n) + ", not 1");
  }
  if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
    return makeError(who + std::to_string(m.uvs.size()) + " uvs for " + std::to_string(m.positions.size()) +
                     " positions");
  for (std::size_t i = 0; i < m.uvs.size(); ++i) {
    if (!m.uvs[i].allFinite()) return makeError(who + "uv " + std::to_string(i) + " is not finite");
  }
  if (!m.colours.empty() && m.colours.size() != m.positions.size())
    return makeError(who + std::to_string(m.colours.size()) + " colours for " + std::to_string(m.positions.size()) +
                     " positions");
  for (std::size_t i = 0; i < m.colours.size(); ++i) {
    const Vec3f& c = m.colours[i];
    if (!(c.minCoeff() >= 0.0f && c.maxCoeff() <= 1.0f))
      return makeError(who + "colour " + std::to_string(i) + " is outside [0, 1]");
  }
  for (int c = 0; c < 3; ++c) {
    if (!(m.albedo[c] >= 0.0f && m.albedo[c] <= 1.0f))
      return makeError(who + "albedo channel " + std::to_string(c) + " = " + std::to_string(m.albedo[c]) +
                       " is outside [0, 1]");
  }
  return {};
}

void computeVertexNormals(Mesh& m) {
  std::vector<Vec3f> acc(m.positions.size(), Vec3f::Zero());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const Vec3f& a = m.positions[m.indices[t]];
    const Vec3f& b = m.positions[m.indices[t + 1]];
    const Vec3f& c = m.positions[m.indices[t + 2]];
    const Vec3f n = (b - a).cross(c - a);  // length = 2·area: area weighting
    for (int k = 0; k < 3; ++k) acc[m.indices[t + k]] += n;
  }
  m.normals.resize(m.positions.size());
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const float len = acc[i].norm();
    m.normals[i] = len > 1e-20f ? Vec3f(acc[i] / len) : Vec3f(0, 0, 1);
  }
}

void append(Mesh& a, const Mesh& b) {
  if (b.positions.empty()) return;
  const bool first = a.positions.empty();
  const auto base = static_cast<std::uint32_t>(a.positions.size());
  if (!first && (a.uvs.empty() || b.uvs.empty()))
    a.uvs.clear();
  else
    a.uvs.insert(a.uvs.end(), b.uvs.begin(), b.uvs.end());
  if (!first && (a.colours.empty() || b.colours.empty()))
    a.colours.clear();
  else
    a.colours.insert(a.colours.end(), b.colours.begin(), b.colours.end());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  a.indices.reserve(a.indices.size() + b.indices.size());
  for (std::uint32_t i : b.indices) a.indices.push_back(base + i);
}

void transform(Mesh& m, const Eigen::Isometry3f& T) {
  for (auto& p : m.positions) p = T * p;
  for (auto& n : m.normals) n = (T.linear() * n).normalized();
}

Bounds bounds(const Mesh& m) {
  Bounds b;
  if (m.positions.empty()) return b;
  b.min = b.max = m.positions.front();
  for (const auto& p : m.positions) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

namespace {
void fnv(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
}
}  // namespace

std::uint64_t fingerprint(const Mesh& m) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const auto& p : m.positions) {
    for (int k = 0; k < 3; ++k) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, &p[k], 4);
      fnv(h, &bits, 4);
    }
  }
  fnv(h, m.indices.data(), m.indices.size() * sizeof(std::uint32_t));
  return h;
}

}  // namespace facelight::mesh
