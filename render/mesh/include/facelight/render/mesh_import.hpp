#pragma once
// Model import through assimp (glTF 2.0, OBJ, PLY and whatever else the Debian build of assimp reads). All meshes
// of the file are merged with their node transforms applied, triangulated, identical vertices joined and smooth
// normals generated where the file has none.
#include <filesystem>

#include "facelight/render/mesh.hpp"

namespace facelight::mesh {

/// `upAxisY`: glTF and most OBJ exports are y-up; we rotate them to our z-up model frame (x stays, y→z, z→−y).
[[nodiscard]] Result<Mesh> importMesh(const std::filesystem::path& path, bool upAxisY = true);

/// Writes a Wavefront OBJ (positions, normals, faces); for exporting the procedural models.
[[nodiscard]] Status writeObj(const Mesh& m, const std::filesystem::path& path);

}  // namespace facelight::mesh
