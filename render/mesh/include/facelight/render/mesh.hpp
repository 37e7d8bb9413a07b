#pragma once
// A triangle mesh in its model frame: metres, z up, the base of a site model on z = 0 (the marker's ground plane
// when the model is placed on the marker). Positions and normals are float because that is what the GPU reads.
#include <cstdint>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::mesh {

using Vec2f = Eigen::Vector2f;

struct Mesh {
  std::string name;
  std::vector<Vec3f> positions;        ///< metres, model frame
  std::vector<Vec3f> normals;          ///< unit, one per position
  std::vector<std::uint32_t> indices;  ///< three per triangle, counter-clockwise seen from the front (outside)
  Vec3f albedo{0.6f, 0.55f, 0.48f};    ///< diffuse reflectance per colour channel, in [0, 1]
  /// Texture coordinates, empty or one per position: OpenGL's convention, (0, 0) the first texel row of the texture
  /// as uploaded (the bottom of the picture), u right, v up. Vertices on a UV seam are split (same position, own uv).
  std::vector<Vec2f> uvs{};
  /// Linear-light RGB reflectance per vertex in [0, 1], empty or one per position (a scan's vertex colours; they
  /// replace `albedo` where present).
  std::vector<Vec3f> colours{};

  [[nodiscard]] std::size_t vertexCount() const { return positions.size(); }
  [[nodiscard]] std::size_t triangleCount() const { return indices.size() / 3; }
};

/// Rejects: no triangles, an index count not a multiple of 3, an index out of range, a normal count different from
/// the position count, non-finite positions, normals that are not unit (|‖n‖−1| > 1e-3), albedo outside [0, 1],
/// uvs or colours neither empty nor one per position, non-finite uvs, colours outside [0, 1].
[[nodiscard]] Status validate(const Mesh& m);

/// Area-weighted vertex normals from the triangles (vertices shared by triangles are smoothed; split vertices keep
/// hard edges). Vertices that belong to no triangle or only to degenerate ones get +z.
void computeVertexNormals(Mesh& m);

/// Appends `b` to `a` (indices offset). The albedo of `a` is kept. Uvs (colours) are kept when both have them and
/// dropped when either has none.
void append(Mesh& a, const Mesh& b);

/// Applies a rigid transform to positions and normals.
void transform(Mesh& m, const Eigen::Isometry3f& T);

/// Axis-aligned bounds.
struct Bounds {
  Vec3f min{0, 0, 0};
  Vec3f max{0, 0, 0};
  [[nodiscard]] Vec3f centre() const { return 0.5f * (min + max); }
  [[nodiscard]] float radius() const { return 0.5f * (max - min).norm(); }
};
[[nodiscard]] Bounds bounds(const Mesh& m);

/// A stable 64-bit FNV-1a fingerprint of positions and indices, used to pair a transfer asset with its mesh.
[[nodiscard]] std::uint64_t fingerprint(const Mesh& m);

}  // namespace facelight::mesh
