#pragma once
// The transfer asset: a mesh and its per-vertex transfer in one binary file (extension .flprt).
//
// Format, version 1. All integers little-endian, floats IEEE-754 binary32 little-endian.
//   offset size  field
//        0    8  magic "FLPRT\r\n\x1a" (as PNG: catches text-mode and truncated-at-EOF-byte transfers)
//        8    4  u32 version = 1
//       12    4  u32 header bytes = 80
//       16    4  u32 transfer kind (0 unshadowed, 1 shadowed, 2 interreflected)
//       20    4  u32 max band L (coefficients per channel: (L+1)²)
//       24    4  u32 channels (1: albedo not included; 3: R, G, B with albedo)
//       28    4  u32 vertex count V
//       32    4  u32 triangle count T
//       36    4  u32 samples (directions per vertex used by the bake)
//       40    4  u32 bounces (interreflection)
//       44   12  f32 albedo R, G, B
//       56    8  u64 bake seed
//       64    8  u64 mesh fingerprint (mesh::fingerprint of positions and indices)
//       72    8  u64 checksum: FNV-1a 64 over bytes [0, 72) then the whole payload
//       80       payload: positions f32[V][3], normals f32[V][3], indices u32[T][3], transfer f32[V][channels][(L+1)²]
// Nothing follows the payload. The reader rejects, with a message naming the source and the reason: a short
// header, a wrong magic, another version, an unknown kind, channels not 1 or 3 (or not matching the kind), a band
// above kMaxTransferBand, counts whose payload would exceed 4 GiB, a file shorter or longer than its counts say,
// a checksum mismatch, an invalid mesh and a fingerprint that does not match the mesh.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::prt {

inline constexpr std::uint32_t kAssetVersion = 1;
inline constexpr std::size_t kAssetHeaderBytes = 80;

struct PrtAsset {
  mesh::Mesh mesh;
  TransferSet transfer;
};

/// Serialises; errors when the transfer does not fit the mesh.
[[nodiscard]] Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a);
/// Parses and checks everything above. `source` names the data in error messages (a path, "memory").
[[nodiscard]] Result<PrtAsset> decodeAsset(std::span<const std::uint8_t> bytes, std::string_view source);

[[nodiscard]] Status writeAsset(const PrtAsset& a, const std::filesystem::path& path);
[[nodiscard]] Result<PrtAsset> readAsset(const std::filesystem::path& path);

}  // namespace facelight::prt
