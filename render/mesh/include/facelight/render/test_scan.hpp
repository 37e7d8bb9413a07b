#pragma once
// A deterministic textured procedural "scan" for tests and measurements (no third-party mesh in the repository): a
// vessel of revolution (an amphora-like profile, 0.6 m tall, z up, base on z = 0, open at the mouth) with seeded
// smooth relief on its surface, a UV seam down one side and another around its base disc, and a painted texture
// (terracotta, black bands, a key pattern, texel noise). Exported through assimp's exporters as a photogrammetry
// tool would: .glb (y up, texture embedded), .obj + .mtl + .png (y up), .ply with vertex colours (z up).
#include <cstdint>
#include <filesystem>

#include "facelight/render/mesh.hpp"
#include "facelight/render/texture.hpp"

namespace facelight::mesh {

struct TestScanParams {
  int segments = 96;  ///< around; triangles = 2·segments·rings + segments (the base)
  int rings = 48;     ///< up the side
  float height = 0.6f;
  float relief = 0.002f;  ///< metres, amplitude of the seeded surface relief
  int texturePx = 512;    ///< the painted texture is texturePx × texturePx
  std::uint64_t seed = 7;
};
/// segments and rings for about `triangles` triangles (segments = 2·rings).
[[nodiscard]] TestScanParams testScanParamsFor(std::size_t triangles);

struct TestScan {
  Mesh mesh;             ///< z up, metres; uvs and (the texture sampled at the uvs, linear) colours
  TextureImage texture;  ///< sRGB, row 0 = v = 0
};
[[nodiscard]] TestScan makeTestScan(const TestScanParams& p = {});

/// Writes DIR/STEM.glb, DIR/STEM.obj + STEM.mtl + STEM.png and DIR/STEM.ply (creates DIR).
[[nodiscard]] Status exportTestScan(const TestScan& s, const std::filesystem::path& dir,
                                    const std::string& stem = "vessel");

}  // namespace facelight::mesh
