#include "facelight/render/prt_asset.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <string>

namespace facelight::prt {
namespace {

static_assert(std::endian::native == std::endian::little, "the .flprt writer assumes a little-endian host");

constexpr char kMagic[8] = {'F', 'L', 'P', 'R', 'T', '\r', '\n', '\x1a'};
constexpr std::size_t kChecksumOffset = 72;

void fnv(std::uint64_t& h, const std::uint8_t* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
}

template <class T>
void put(std::vector<std::uint8_t>& out, std::size_t offset, T v) {
  std::memcpy(out.data() + offset, &v, sizeof v);
}
template <class T>
T get(std::span<const std::uint8_t> in, std::size_t offset) {
  T v;
  std::memcpy(&v, in.data() + offset, sizeof v);
  return v;
}
template <class T>
void putArray(std::vector<std::uint8_t>& out, const T* data, std::size_t bytes) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(data);
  out.insert(out.end(), p, p + bytes);
}

struct Sizes {
  std::uint64_t positions, normals, indices, transfer;
  [[nodiscard]] std::uint64_t total() const { return positions + normals + indices + transfer; }
};
Sizes sizesFor(std::uint64_t v, std::uint64_t t, std::uint64_t channels, std::uint64_t coeffs) {
  return {12 * v, 12 * v, 12 * t, 4 * v * channels * coeffs};
}

/// The transfer fields both versions share: kind, band, channels.
Status checkTransferFields(std::uint32_t kind, std::uint32_t band, std::uint32_t channels, const std::string& who) {
  if (kind > 2) return makeError(who + "unknown transfer kind " + std::to_string(kind));
  if (band > static_cast<std::uint32_t>(kMaxTransferBand))
    return makeError(who + "band " + std::to_string(band) + " above the maximum " + std::to_string(kMaxTransferBand));
  const bool wantThree = kind == static_cast<std::uint32_t>(TransferKind::Interreflected);
  if (channels != (wantThree ? 3u : 1u))
    return makeError(who + std::to_string(channels) + " channels for " +
                     std::string(toString(static_cast<TransferKind>(kind))) + " transfer (expected " +
                     (wantThree ? "3" : "1") + ")");
  return {};
}

/// The transfer header fields both versions share (bytes 16..64), into `tr`; the coefficients are the caller's.
void readTransferHeader(std::span<const std::uint8_t> in, TransferSet& tr) {
  tr.kind = static_cast<TransferKind>(get<std::uint32_t>(in, 16));
  tr.maxBand = static_cast<int>(get<std::uint32_t>(in, 20));
  tr.channels = static_cast<int>(get<std::uint32_t>(in, 24));
  tr.vertexCount = get<std::uint32_t>(in, 28);
  tr.samples = get<std::uint32_t>(in, 36);
  tr.bounces = static_cast<int>(get<std::uint32_t>(in, 40));
  tr.seed = get<std::uint64_t>(in, 56);
}

/// The header fields both versions share (bytes 0..72: magic, version, header size, transfer, mesh counts, albedo,
/// seed, the mesh's fingerprint), readTransferHeader's mirror; the checksum at 72 and a v2's fields from 80 are the
/// caller's.
void writeSharedHeader(std::vector<std::uint8_t>& out, const PrtAsset& a, std::uint32_t version,
                       std::uint32_t headerBytes) {
  const auto& m = a.mesh;
  const auto& t = a.transfer;
  std::memcpy(out.data(), kMagic, 8);
  put<std::uint32_t>(out, 8, version);
  put<std::uint32_t>(out, 12, headerBytes);
  put<std::uint32_t>(out, 16, static_cast<std::uint32_t>(t.kind));
  put<std::uint32_t>(out, 20, static_cast<std::uint32_t>(t.maxBand));
  put<std::uint32_t>(out, 24, static_cast<std::uint32_t>(t.channels));
  put<std::uint32_t>(out, 28, static_cast<std::uint32_t>(m.vertexCount()));
  put<std::uint32_t>(out, 32, static_cast<std::uint32_t>(m.triangleCount()));
  put<std::uint32_t>(out, 36, t.samples);
  put<std::uint32_t>(out, 40, static_cast<std::uint32_t>(t.bounces));
  for (int c = 0; c < 3; ++c) put<float>(out, 44 + 4 * static_cast<std::size_t>(c), m.albedo[c]);
  put<std::uint64_t>(out, 56, t.seed);
  put<std::uint64_t>(out, 64, mesh::fingerprint(m));
}

Status checkForEncode(const PrtAsset& a) {
  const auto& m = a.mesh;
  const auto& t = a.transfer;
  if (Status s = mesh::validate(m); !s) return makeError("encode asset: " + s.error().message);
  if (t.vertexCount != m.vertexCount())
    return makeError("encode asset: transfer has " + std::to_string(t.vertexCount) + " vertices, mesh " +
                     std::to_string(m.vertexCount()));
  if (t.channels != 1 && t.channels != 3)
    return makeError("encode asset: channels " + std::to_string(t.channels) + " is not 1 or 3");
  if (t.coeffs.size() != t.vertexCount * static_cast<std::size_t>(t.channels * t.coeffCount()))
    return makeError("encode asset: transfer holds " + std::to_string(t.coeffs.size()) + " floats, expected " +
                     std::to_string(t.vertexCount * static_cast<std::size_t>(t.channels * t.coeffCount())));
  return {};
}

/// Version 1 exactly as it was written before version 2 existed (the procedural models' assets, byte for byte).
Result<std::vector<std::uint8_t>> encodeV1(const PrtAsset& a) {
  const auto& m = a.mesh;
  const auto& t = a.transfer;
  std::vector<std::uint8_t> out(kAssetHeaderBytes, 0);
  writeSharedHeader(out, a, kAssetVersionV1, kAssetHeaderBytes);
  putArray(out, m.positions.data(), 12 * m.positions.size());
  putArray(out, m.normals.data(), 12 * m.normals.size());
  putArray(out, m.indices.data(), 4 * m.indices.size());
  putArray(out, t.coeffs.data(), 4 * t.coeffs.size());
  std::uint64_t h = 0xcbf29ce484222325ULL;
  fnv(h, out.data(), kChecksumOffset);
  fnv(h, out.data() + kAssetHeaderBytes, out.size() - kAssetHeaderBytes);
  put<std::uint64_t>(out, kChecksumOffset, h);
  return out;
}

Result<PrtAsset> decodeV1(std::span<const std::uint8_t> in, std::string_view source, const std::string& who) {
  if (in.size() < kAssetHeaderBytes)
    return makeError(who + "truncated header (" + std::to_string(in.size()) + " bytes, need " +
                     std::to_string(kAssetHeaderBytes) + ")");
  if (get<std::uint32_t>(in, 12) != kAssetHeaderBytes)
    return makeError(who + "header size " + std::to_string(get<std::uint32_t>(in, 12)) + " is not " +
                     std::to_string(kAssetHeaderBytes));
  const auto kind = get<std::uint32_t>(in, 16);
  const auto band = get<std::uint32_t>(in, 20);
  const auto channels = get<std::uint32_t>(in, 24);
  const auto v = get<std::uint32_t>(in, 28);
  const auto t = get<std::uint32_t>(in, 32);
  if (Status st = checkTransferFields(kind, band, channels, who); !st) return st.error();
  const Sizes sz = sizesFor(v, t, channels, static_cast<std::uint64_t>(shCount(static_cast<int>(band))));
  if (sz.total() > (std::uint64_t{1} << 32)) return makeError(who + "counts describe a payload above 4 GiB");
  const std::uint64_t want = kAssetHeaderBytes + sz.total();
  if (in.size() < want)
    return makeError(who + "truncated: " + std::to_string(in.size()) + " bytes, the header describes " +
                     std::to_string(want));
  if (in.size() > want)
    return makeError(who + std::to_string(in.size() - want) + " unexpected bytes after the payload");
  std::uint64_t h = 0xcbf29ce484222325ULL;
  fnv(h, in.data(), kChecksumOffset);
  fnv(h, in.data() + kAssetHeaderBytes, in.size() - kAssetHeaderBytes);
  if (h != get<std::uint64_t>(in, kChecksumOffset)) return makeError(who + "checksum mismatch (corrupt file)");

  PrtAsset a;
  auto& m = a.mesh;
  m.name = std::filesystem::path(std::string(source)).stem().string();
  for (int c = 0; c < 3; ++c) m.albedo[c] = get<float>(in, 44 + 4 * static_cast<std::size_t>(c));
  m.positions.resize(v);
  m.normals.resize(v);
  m.indices.resize(3 * static_cast<std::size_t>(t));
  std::size_t off = kAssetHeaderBytes;
  for (std::uint32_t i = 0; i < v; ++i) {
    for (int k = 0; k < 3; ++k) {
      m.positions[i][k] = get<float>(in, off + 12 * i + 4 * static_cast<std::size_t>(k));
      m.normals[i][k] = get<float>(in, off + sz.positions + 12 * i + 4 * static_cast<std::size_t>(k));
    }
  }
  off += sz.positions + sz.normals;
  std::memcpy(m.indices.data(), in.data() + off, sz.indices);
  off += sz.indices;
  auto& tr = a.transfer;
  readTransferHeader(in, tr);
  tr.coeffs.resize(sz.transfer / 4);
  std::memcpy(tr.coeffs.data(), in.data() + off, sz.transfer);
  if (Status s = mesh::validate(m); !s) return makeError(who + s.error().message);
  if (mesh::fingerprint(m) != get<std::uint64_t>(in, 64))
    return makeError(who + "mesh fingerprint does not match its header");
  a.version = kAssetVersionV1;
  return a;
}

// ---- version 2 ------------------------------------------------------------------------------------------------
constexpr std::uint32_t kFlagUvs = 1u << 0;
constexpr std::uint32_t kFlagColours = 1u << 1;
constexpr std::uint32_t kFlagTexture = 1u << 2;
constexpr std::uint32_t kFlagNoReceiverAlbedo = 1u << 3;
constexpr std::uint32_t kKnownFlags = kFlagUvs | kFlagColours | kFlagTexture | kFlagNoReceiverAlbedo;
constexpr std::uint32_t kTextureRgb8Srgb = 1;

std::uint64_t pad4(std::uint64_t n) { return (n + 3) & ~std::uint64_t{3}; }

std::uint64_t levelBytes(std::uint64_t w, std::uint64_t h, std::uint32_t l) {
  return pad4(std::max<std::uint64_t>(1, w >> l) * std::max<std::uint64_t>(1, h >> l) * 3);
}

void padTo4(std::vector<std::uint8_t>& out) {
  while (out.size() % 4 != 0) out.push_back(0);
}

Result<std::vector<std::uint8_t>> encodeV2(const PrtAsset& a) {
  const auto& m = a.mesh;
  const auto& t = a.transfer;
  if (m.name.size() > kAssetMaxNameBytes)
    return makeError("encode asset: name of " + std::to_string(m.name.size()) + " bytes (at most " +
                     std::to_string(kAssetMaxNameBytes) + ")");
  if (m.name.find('\0') != std::string::npos) return makeError("encode asset: name contains a NUL byte");
  if (Status s = mesh::validate(a.texture); !s) return makeError("encode asset: " + s.error().message);
  if (!a.texture.empty() && m.uvs.empty()) return makeError("encode asset: a texture without uvs");
  if (!a.texture.empty() &&
      (a.texture.levels[0].width > kAssetMaxTextureSide || a.texture.levels[0].height > kAssetMaxTextureSide))
    return makeError("encode asset: texture above " + std::to_string(kAssetMaxTextureSide) + " texels a side");
  if (!t.receiverAlbedoIncluded && t.channels != 3)
    return makeError("encode asset: 'receiver albedo excluded' is for 3-channel transfer only");
  std::uint32_t flags = 0;
  if (!m.uvs.empty()) flags |= kFlagUvs;
  if (!m.colours.empty()) flags |= kFlagColours;
  if (!a.texture.empty()) flags |= kFlagTexture;
  if (t.channels == 3 && !t.receiverAlbedoIncluded) flags |= kFlagNoReceiverAlbedo;
  std::vector<std::uint8_t> out(kAssetHeaderBytesV2, 0);
  writeSharedHeader(out, a, 2, kAssetHeaderBytesV2);
  put<std::uint32_t>(out, 80, flags);
  put<std::uint32_t>(out, 84, static_cast<std::uint32_t>(m.name.size()));
  if (!a.texture.empty()) {
    put<std::uint32_t>(out, 88, static_cast<std::uint32_t>(a.texture.levels.size()));
    put<std::uint32_t>(out, 92, static_cast<std::uint32_t>(a.texture.levels[0].width));
    put<std::uint32_t>(out, 96, static_cast<std::uint32_t>(a.texture.levels[0].height));
    put<std::uint32_t>(out, 100, kTextureRgb8Srgb);
    put<std::uint32_t>(out, 104, a.texture.repeat ? 0u : 1u);
  }
  putArray(out, m.name.data(), m.name.size());
  padTo4(out);
  putArray(out, m.positions.data(), 12 * m.positions.size());
  putArray(out, m.normals.data(), 12 * m.normals.size());
  putArray(out, m.indices.data(), 4 * m.indices.size());
  putArray(out, t.coeffs.data(), 4 * t.coeffs.size());
  for (const auto& uv : m.uvs) putArray(out, uv.data(), 8);
  for (const auto& c : m.colours) putArray(out, c.data(), 12);
  for (const auto& level : a.texture.levels) {
    putArray(out, level.rgb.data(), level.rgb.size());
    padTo4(out);
  }
  std::uint64_t h = 0xcbf29ce484222325ULL;
  fnv(h, out.data(), kChecksumOffset);
  fnv(h, out.data() + kAssetHeaderBytes, out.size() - kAssetHeaderBytes);
  put<std::uint64_t>(out, kChecksumOffset, h);
  return out;
}

Result<PrtAsset> decodeV2(std::span<const std::uint8_t> in, const std::string& who) {
  if (in.size() < kAssetHeaderBytesV2)
    return makeError(who + "truncated header (" + std::to_string(in.size()) + " bytes, version 2 needs " +
                     std::to_string(kAssetHeaderBytesV2) + ")");
  if (get<std::uint32_t>(in, 12) != kAssetHeaderBytesV2)
    return makeError(who + "header size " + std::to_string(get<std::uint32_t>(in, 12)) + " is not " +
                     std::to_string(kAssetHeaderBytesV2) + " (version 2)");
  const auto kind = get<std::uint32_t>(in, 16);
  const auto band = get<std::uint32_t>(in, 20);
  const auto channels = get<std::uint32_t>(in, 24);
  const auto v = get<std::uint32_t>(in, 28);
  const auto t = get<std::uint32_t>(in, 32);
  const auto flags = get<std::uint32_t>(in, 80);
  const auto nameBytes = get<std::uint32_t>(in, 84);
  const auto levels = get<std::uint32_t>(in, 88);
  const auto tw = get<std::uint32_t>(in, 92);
  const auto th = get<std::uint32_t>(in, 96);
  const auto format = get<std::uint32_t>(in, 100);
  const auto wrap = get<std::uint32_t>(in, 104);
  if (Status st = checkTransferFields(kind, band, channels, who); !st) return st.error();
  if ((flags & ~kKnownFlags) != 0) return makeError(who + "unknown flag bits " + std::to_string(flags & ~kKnownFlags));
  for (std::size_t i = 108; i < kAssetHeaderBytesV2; ++i)
    if (in[i] != 0) return makeError(who + "reserved header byte " + std::to_string(i) + " is not 0");
  if ((flags & kFlagNoReceiverAlbedo) != 0 && channels != 3)
    return makeError(who + "'receiver albedo excluded' set for 1-channel transfer");
  if (nameBytes > kAssetMaxNameBytes)
    return makeError(who + "name of " + std::to_string(nameBytes) + " bytes (at most " +
                     std::to_string(kAssetMaxNameBytes) + ")");
  const bool hasTexture = (flags & kFlagTexture) != 0;
  if (hasTexture) {
    if ((flags & kFlagUvs) == 0) return makeError(who + "a texture without uvs");
    if (format != kTextureRgb8Srgb) return makeError(who + "unknown texture format " + std::to_string(format));
    if (wrap > 1) return makeError(who + "unknown texture wrap " + std::to_string(wrap));
    if (tw == 0 || th == 0 || tw > static_cast<std::uint32_t>(kAssetMaxTextureSide) ||
        th > static_cast<std::uint32_t>(kAssetMaxTextureSide))
      return makeError(who + "texture size " + std::to_string(tw) + "x" + std::to_string(th) + " outside 1.." +
                       std::to_string(kAssetMaxTextureSide));
    const auto maxLevels = static_cast<std::uint32_t>(std::bit_width(std::max(tw, th)));
    if (levels == 0 || levels > maxLevels)
      return makeError(who + std::to_string(levels) + " texture levels for " + std::to_string(tw) + "x" +
                       std::to_string(th) + " (1.." + std::to_string(maxLevels) + ")");
  } else if (levels != 0 || tw != 0 || th != 0 || format != 0 || wrap != 0) {
    return makeError(who + "texture fields set without the texture flag");
  }
  const Sizes sz = sizesFor(v, t, channels, static_cast<std::uint64_t>(shCount(static_cast<int>(band))));
  const std::uint64_t uvBytes = (flags & kFlagUvs) != 0 ? 8ull * v : 0;
  const std::uint64_t colourBytes = (flags & kFlagColours) != 0 ? 12ull * v : 0;
  std::uint64_t textureBytes = 0;
  for (std::uint32_t l = 0; l < levels; ++l) textureBytes += levelBytes(tw, th, l);
  const std::uint64_t payload = pad4(nameBytes) + sz.total() + uvBytes + colourBytes + textureBytes;
  if (payload > (std::uint64_t{1} << 32)) return makeError(who + "counts describe a payload above 4 GiB");
  const std::uint64_t want = kAssetHeaderBytesV2 + payload;
  if (in.size() < want)
    return makeError(who + "truncated: " + std::to_string(in.size()) + " bytes, the header describes " +
                     std::to_string(want));
  if (in.size() > want)
    return makeError(who + std::to_string(in.size() - want) + " unexpected bytes after the payload");
  std::uint64_t h = 0xcbf29ce484222325ULL;
  fnv(h, in.data(), kChecksumOffset);
  fnv(h, in.data() + kAssetHeaderBytes, in.size() - kAssetHeaderBytes);
  if (h != get<std::uint64_t>(in, kChecksumOffset)) return makeError(who + "checksum mismatch (corrupt file)");

  PrtAsset a;
  a.version = 2;
  auto& m = a.mesh;
  std::size_t off = kAssetHeaderBytesV2;
  m.name.assign(reinterpret_cast<const char*>(in.data() + off), nameBytes);
  if (m.name.find('\0') != std::string::npos) return makeError(who + "name contains a NUL byte");
  off += pad4(nameBytes);
  for (int c = 0; c < 3; ++c) m.albedo[c] = get<float>(in, 44 + 4 * static_cast<std::size_t>(c));
  auto readVec = [&](auto& dst, std::size_t count, std::size_t floats) {
    dst.resize(count);
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < floats; ++k) dst[i][static_cast<int>(k)] = get<float>(in, off + 4 * (floats * i + k));
    off += 4 * floats * count;
  };
  readVec(m.positions, v, 3);
  readVec(m.normals, v, 3);
  m.indices.resize(3 * static_cast<std::size_t>(t));
  std::memcpy(m.indices.data(), in.data() + off, sz.indices);
  off += sz.indices;
  auto& tr = a.transfer;
  readTransferHeader(in, tr);
  tr.receiverAlbedoIncluded = (flags & kFlagNoReceiverAlbedo) == 0;
  tr.coeffs.resize(sz.transfer / 4);
  std::memcpy(tr.coeffs.data(), in.data() + off, sz.transfer);
  off += sz.transfer;
  if ((flags & kFlagUvs) != 0) readVec(m.uvs, v, 2);
  if ((flags & kFlagColours) != 0) readVec(m.colours, v, 3);
  a.texture.repeat = wrap == 0;
  for (std::uint32_t l = 0; l < levels; ++l) {
    mesh::TextureImage im;
    im.width = static_cast<int>(std::max<std::uint32_t>(1, tw >> l));
    im.height = static_cast<int>(std::max<std::uint32_t>(1, th >> l));
    const std::size_t bytes = static_cast<std::size_t>(im.width) * static_cast<std::size_t>(im.height) * 3;
    im.rgb.assign(in.data() + off, in.data() + off + bytes);
    off += levelBytes(tw, th, l);
    a.texture.levels.push_back(std::move(im));
  }
  if (Status s = mesh::validate(m); !s) return makeError(who + s.error().message);
  if (mesh::fingerprint(m) != get<std::uint64_t>(in, 64))
    return makeError(who + "mesh fingerprint does not match its header");
  return a;
}

}  // namespace

std::uint32_t minimumVersion(const PrtAsset& a) {
  const bool v2 = !a.mesh.uvs.empty() || !a.mesh.colours.empty() || !a.texture.empty() ||
                  (a.transfer.channels == 3 && !a.transfer.receiverAlbedoIncluded);
  return v2 ? 2u : kAssetVersionV1;
}

Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a) { return encodeAsset(a, minimumVersion(a)); }

Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a, std::uint32_t version) {
  if (Status s = checkForEncode(a); !s) return s.error();
  if (version == kAssetVersionV1) {
    if (minimumVersion(a) > kAssetVersionV1)
      return makeError(
          "encode asset: version 1 cannot carry uvs, vertex colours, a texture or transfer without "
          "the receiver's albedo (write version 2)");
    return encodeV1(a);
  }
  if (version == 2) return encodeV2(a);
  return makeError("encode asset: version " + std::to_string(version) + " is not one this code writes (1, 2)");
}

Result<PrtAsset> decodeAsset(std::span<const std::uint8_t> in, std::string_view source) {
  const std::string who = "transfer asset '" + std::string(source) + "': ";
  if (in.size() < kAssetHeaderBytes)
    return makeError(who + "truncated header (" + std::to_string(in.size()) + " bytes, need " +
                     std::to_string(kAssetHeaderBytes) + ")");
  if (std::memcmp(in.data(), kMagic, 8) != 0) return makeError(who + "not a facelight transfer file (bad magic)");
  const auto version = get<std::uint32_t>(in, 8);
  if (version == kAssetVersionV1) return decodeV1(in, source, who);
  if (version == 2) return decodeV2(in, who);
  return makeError(who + "version " + std::to_string(version) +
                   " is not supported (this reader knows versions 1 and 2; a newer facelight-bake wrote it: update "
                   "facelight, or re-bake the model with this facelight-bake)");
}

Status writeFileAtomically(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  // Write beside and rename, so a crash never leaves a half-written file under the final name.
  const auto tmp = std::filesystem::path(path.string() + ".tmp");
  std::error_code ec;
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return makeError("'" + tmp.string() + "': cannot open for writing");
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) {
      f.close();
      std::filesystem::remove(tmp, ec);
      return makeError("'" + tmp.string() + "': write failed");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return makeError("'" + path.string() + "': rename failed: " + ec.message());
  }
  return {};
}

Status writeAsset(const PrtAsset& a, const std::filesystem::path& path) {
  return writeAsset(a, path, minimumVersion(a));
}

Status writeAsset(const PrtAsset& a, const std::filesystem::path& path, std::uint32_t version) {
  auto bytes = encodeAsset(a, version);
  if (!bytes) return bytes.error();
  return writeFileAtomically(path, *bytes);
}

Result<PrtAsset> readAsset(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return makeError("transfer asset '" + path.string() + "': cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) return makeError("transfer asset '" + path.string() + "': read error");
  return decodeAsset(bytes, path.string());
}

}  // namespace facelight::prt
