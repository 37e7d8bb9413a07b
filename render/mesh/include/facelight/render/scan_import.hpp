#pragma once
// Importing a scanned find (photogrammetry output: glTF 2.0 .glb/.gltf, OBJ + MTL + texture, PLY with vertex
// colours) through assimp into the model frame (metres, z up) with its colour: the base-colour texture with the
// mesh's UVs, or the vertex colours, or a uniform albedo — and everything that was wrong with the file said.
//
// What is done with bad input (each is a note, or an error when the mesh cannot be used):
//   no normals                 area-weighted vertex normals computed (smoothed across UV seams)         note
//   no UVs / no texture        vertex colours if the file has them, else the material's (or a default) albedo  note
//   a missing texture file     named; vertex colours or uniform albedo used                            note
//   degenerate triangles       (a repeated corner or zero area) dropped, counted                       note
//   non-manifold edges         (shared by more than two triangles) counted                             note
//   NaN / infinite positions   refused, with the count                                                 error
//   a file above the limit     refused before assimp reads it, with its size and the limit            error
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/texture.hpp"

namespace facelight::mesh {

enum class Unit { Metre, Centimetre, Millimetre };
[[nodiscard]] Result<Unit> unitFromString(std::string_view s);  ///< "m", "cm", "mm"
[[nodiscard]] std::string_view toString(Unit u);
[[nodiscard]] double metresPer(Unit u);

enum class UpAxis { Auto, Y, Z };  ///< Auto: y for glTF (its specification), y (said) for OBJ and PLY
[[nodiscard]] Result<UpAxis> upAxisFromString(std::string_view s);  ///< "auto", "y", "z"

enum class ColourSource { Texture, VertexColours, Uniform };
[[nodiscard]] std::string_view toString(ColourSource c);

struct ScanImportOptions {
  Unit unit = Unit::Metre;
  bool unitGiven = false;  ///< --unit was on the command line (for the notes)
  UpAxis up = UpAxis::Auto;
  std::uint64_t maxFileBytes = std::uint64_t{1024} << 20;
};

struct ScanImport {
  Mesh mesh;             ///< metres, z up; uvs when colour == Texture, colours when VertexColours
  TextureImage texture;  ///< full size as read, sRGB (empty unless colour == Texture)
  bool textureRepeat = true;
  ColourSource colour = ColourSource::Uniform;
  std::string textureName;  ///< the material's texture reference ("*0" for an embedded one)
  char upUsed = 'y';        ///< 'y' or 'z'
  std::uint64_t fileBytes = 0;
  std::size_t meshesInFile = 0;
  std::size_t degenerateDropped = 0;
  std::size_t nonManifoldEdges = 0;
  std::size_t borderEdges = 0;  ///< edges of one triangle (holes, an open bottom)
  bool normalsComputed = false;
  std::vector<std::string> notes;  ///< for stderr, one line each
};

[[nodiscard]] Result<ScanImport> importScan(const std::filesystem::path& path, const ScanImportOptions& o = {});

/// Area-weighted vertex normals with vertices of equal position welded (so a UV seam is not a shading seam).
void computeWeldedNormals(Mesh& m);

/// Edges of the position-welded mesh used by one triangle (border) and by more than two (non-manifold).
struct EdgeCounts {
  std::size_t border = 0;
  std::size_t nonManifold = 0;
};
[[nodiscard]] EdgeCounts countEdges(const Mesh& m);

}  // namespace facelight::mesh
