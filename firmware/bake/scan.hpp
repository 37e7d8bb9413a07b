#pragma once
// facelight-bake SCAN -o find.flprt: a scanned find (glTF/OBJ/PLY) imported with its colour, simplified to a
// triangle budget, its texture downsized with mips, its transfer baked, written as a version-2 asset (scan.cpp).
#include <cstdint>
#include <filesystem>
#include <string>

#include "facelight/render/scan_import.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::bake {

struct ScanOptions {
  std::filesystem::path input;
  std::filesystem::path output;
  std::filesystem::path report;  ///< --report: JSON (empty: none)
  std::filesystem::path place;   ///< --place: a find.toml to check (written as a template when absent)
  std::size_t triangles = 100000;
  int texturePx = 1024;
  mesh::ScanImportOptions import;
  prt::BakeSettings bake;
  unsigned threads = 1;
  prt::RayBackend backend = prt::RayBackend::Best;
  bool lockBorder = true;
  bool recentre = true;  ///< centre x, y on 0 and put the base on z = 0 (the model frame's convention)
  std::size_t errorSamples = 200000;
  std::string commandLine;
};

/// 0 written, 1 a bad input or a failed write (nothing written under the output names), 2 bad options.
int runScanBake(const ScanOptions& o);

/// facelight-bake --make-test-scan DIR: the deterministic textured vessel as vessel.glb, .obj + .mtl + .png, .ply.
int runMakeTestScan(const std::filesystem::path& dir, std::size_t triangles, int texturePx);

}  // namespace facelight::bake
