#pragma once
// The transfer asset: a mesh and its per-vertex transfer in one binary file (extension .flprt). Two versions; this
// code reads both and writes each (the procedural models are written as version 1, byte for byte as before; a scan
// needs version 2). A reader refuses a version it does not know, naming it and the versions it knows.
//
// All integers little-endian, floats IEEE-754 binary32 little-endian. Both versions share the first 80 bytes:
//   offset size  field
//        0    8  magic "FLPRT\r\n\x1a" (as PNG: catches text-mode and truncated-at-EOF-byte transfers)
//        8    4  u32 version = 1 or 2
//       12    4  u32 header bytes = 80 (version 1) or 128 (version 2)
//       16    4  u32 transfer kind (0 unshadowed, 1 shadowed, 2 interreflected)
//       20    4  u32 max band L (coefficients per channel: (L+1)²)
//       24    4  u32 channels (1: albedo not included; 3: R, G, B with albedo)
//       28    4  u32 vertex count V
//       32    4  u32 triangle count T
//       36    4  u32 samples (directions per vertex used by the bake)
//       40    4  u32 bounces (interreflection)
//       44   12  f32 albedo R, G, B (uniform, linear; in version 2 used where there are no colours and no texture)
//       56    8  u64 bake seed
//       64    8  u64 mesh fingerprint (mesh::fingerprint of positions and indices)
//       72    8  u64 checksum: FNV-1a 64 over bytes [0, 72) then everything after the header
//
// Version 1: the payload at 80: positions f32[V][3], normals f32[V][3], indices u32[T][3],
//   transfer f32[V][channels][(L+1)²]. Nothing follows.
//
// Version 2 (a scanned find: its colour as the renderer samples it, its name):
//       80    4  u32 flags: bit 0 uvs, bit 1 vertex colours, bit 2 texture, bit 3 the receiver's albedo is NOT in
//                the 3-channel transfer (the renderer multiplies the albedo it samples: texture, vertex colour or
//                the uniform one; the bounced light keeps its albedo); other bits 0
//       84    4  u32 name bytes N (UTF-8, no NUL, ≤ 1024)
//       88    4  u32 texture mip levels M (≥ 1 with bit 2, else 0)
//       92    4  u32 texture width W (level 0; ≤ 16384; 0 without a texture)
//       96    4  u32 texture height H
//      100    4  u32 texture format: 0 none, 1 RGB8 sRGB (upload as GL_SRGB8: the GPU decodes to linear when it
//                samples; rows tightly packed, GL_UNPACK_ALIGNMENT 1)
//      104    4  u32 texture wrap: 0 repeat, 1 clamp to edge
//      108   20  reserved, 0
//      128       payload, each part starting on a multiple of 4 bytes:
//                name u8[N], zero-padded to a multiple of 4
//                positions f32[V][3], normals f32[V][3], indices u32[T][3], transfer f32[V][channels][(L+1)²]
//                uvs f32[V][2]          (bit 0) OpenGL's convention: v = 0 is texture row 0
//                colours f32[V][3]      (bit 1) linear RGB in [0, 1]
//                texture levels 0..M−1  (bit 2) level l: max(1, W>>l) × max(1, H>>l) texels, u8[h][w][3], row 0
//                                       first (v = 0: the bottom of the picture), each level zero-padded to 4 bytes
//                Nothing follows. A texture needs uvs; bit 3 needs 3 channels.
//
// The reader rejects, with a message naming the source and the reason: a short header, a wrong magic, an unknown
// version, a wrong header size, an unknown kind, channels not 1 or 3 (or not matching the kind), a band above
// kMaxTransferBand, counts whose payload would exceed 4 GiB, a file shorter or longer than its counts say, a
// checksum mismatch, an invalid mesh and a fingerprint that does not match the mesh; in version 2 also unknown flag
// bits, non-zero reserved bytes, a name too long or with a NUL, a texture without uvs, a texture of an unknown
// format or wrap, of a size above 16384 or with more levels than halving gives, colours outside [0, 1].
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::prt {

inline constexpr std::uint32_t kAssetVersionV1 = 1;
inline constexpr std::uint32_t kAssetVersion = 2;  ///< the newest version this code reads and writes
inline constexpr std::size_t kAssetHeaderBytes = 80;
inline constexpr std::size_t kAssetHeaderBytesV2 = 128;
inline constexpr std::size_t kAssetMaxNameBytes = 1024;
inline constexpr int kAssetMaxTextureSide = 16384;

struct PrtAsset {
  mesh::Mesh mesh;  ///< version 2 also carries its name, uvs and colours
  TransferSet transfer;
  mesh::TextureMips texture{};  ///< version 2 only; empty: none
  std::uint32_t version{0};     ///< set by decodeAsset (the version it read); encodeAsset does not look at it
};

/// The lowest version that carries `a`: 1 unless it has uvs, colours, a texture or 3-channel transfer without the
/// receiver's albedo.
[[nodiscard]] std::uint32_t minimumVersion(const PrtAsset& a);

/// Serialises as minimumVersion(a) (so a procedural model stays version 1, byte for byte); errors when the
/// transfer does not fit the mesh.
[[nodiscard]] Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a);
/// Serialises as `version` (1 or 2); version 1 errors when the asset has what only version 2 carries.
[[nodiscard]] Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a, std::uint32_t version);
/// Parses and checks everything above. `source` names the data in error messages (a path, "memory"). A version-1
/// asset's name is the stem of `source`.
[[nodiscard]] Result<PrtAsset> decodeAsset(std::span<const std::uint8_t> bytes, std::string_view source);

/// Write to PATH.tmp and rename over PATH: a crash or an error never leaves a half-written asset under PATH.
[[nodiscard]] Status writeAsset(const PrtAsset& a, const std::filesystem::path& path);
[[nodiscard]] Status writeAsset(const PrtAsset& a, const std::filesystem::path& path, std::uint32_t version);
[[nodiscard]] Result<PrtAsset> readAsset(const std::filesystem::path& path);

/// Writes `bytes` to PATH.tmp, then renames it over PATH (the tmp file is removed on failure).
[[nodiscard]] Status writeFileAtomically(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

}  // namespace facelight::prt
