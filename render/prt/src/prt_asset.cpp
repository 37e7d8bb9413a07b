#include "facelight/render/prt_asset.hpp"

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

}  // namespace

Result<std::vector<std::uint8_t>> encodeAsset(const PrtAsset& a) {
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
  std::vector<std::uint8_t> out(kAssetHeaderBytes, 0);
  std::memcpy(out.data(), kMagic, 8);
  put<std::uint32_t>(out, 8, kAssetVersion);
  put<std::uint32_t>(out, 12, kAssetHeaderBytes);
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

Result<PrtAsset> decodeAsset(std::span<const std::uint8_t> in, std::string_view source) {
  const std::string who = "transfer asset '" + std::string(source) + "': ";
  if (in.size() < kAssetHeaderBytes)
    return makeError(who + "truncated header (" + std::to_string(in.size()) + " bytes, need " +
                     std::to_string(kAssetHeaderBytes) + ")");
  if (std::memcmp(in.data(), kMagic, 8) != 0) return makeError(who + "not a facelight transfer file (bad magic)");
  const auto version = get<std::uint32_t>(in, 8);
  if (version != kAssetVersion)
    return makeError(who + "version " + std::to_string(version) + " is not supported (this reader knows " +
                     std::to_string(kAssetVersion) + ")");
  if (get<std::uint32_t>(in, 12) != kAssetHeaderBytes)
    return makeError(who + "header size " + std::to_string(get<std::uint32_t>(in, 12)) + " is not " +
                     std::to_string(kAssetHeaderBytes));
  const auto kind = get<std::uint32_t>(in, 16);
  const auto band = get<std::uint32_t>(in, 20);
  const auto channels = get<std::uint32_t>(in, 24);
  const auto v = get<std::uint32_t>(in, 28);
  const auto t = get<std::uint32_t>(in, 32);
  if (kind > 2) return makeError(who + "unknown transfer kind " + std::to_string(kind));
  if (band > static_cast<std::uint32_t>(kMaxTransferBand))
    return makeError(who + "band " + std::to_string(band) + " above the maximum " + std::to_string(kMaxTransferBand));
  const bool wantThree = kind == static_cast<std::uint32_t>(TransferKind::Interreflected);
  if (channels != (wantThree ? 3u : 1u))
    return makeError(who + std::to_string(channels) + " channels for " +
                     std::string(toString(static_cast<TransferKind>(kind))) + " transfer (expected " +
                     (wantThree ? "3" : "1") + ")");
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
  tr.kind = static_cast<TransferKind>(kind);
  tr.maxBand = static_cast<int>(band);
  tr.channels = static_cast<int>(channels);
  tr.vertexCount = v;
  tr.samples = get<std::uint32_t>(in, 36);
  tr.bounces = static_cast<int>(get<std::uint32_t>(in, 40));
  tr.seed = get<std::uint64_t>(in, 56);
  tr.coeffs.resize(sz.transfer / 4);
  std::memcpy(tr.coeffs.data(), in.data() + off, sz.transfer);
  if (Status s = mesh::validate(m); !s) return makeError(who + s.error().message);
  if (mesh::fingerprint(m) != get<std::uint64_t>(in, 64))
    return makeError(who + "mesh fingerprint does not match its header");
  return a;
}

Status writeAsset(const PrtAsset& a, const std::filesystem::path& path) {
  auto bytes = encodeAsset(a);
  if (!bytes) return bytes.error();
  // Write beside and rename, so a crash never leaves a half-written asset under the final name.
  const auto tmp = std::filesystem::path(path.string() + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return makeError("'" + tmp.string() + "': cannot open for writing");
    f.write(reinterpret_cast<const char*>(bytes->data()), static_cast<std::streamsize>(bytes->size()));
    f.flush();
    if (!f) return makeError("'" + tmp.string() + "': write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return makeError("'" + path.string() + "': rename failed: " + ec.message());
  return {};
}

Result<PrtAsset> readAsset(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return makeError("transfer asset '" + path.string() + "': cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) return makeError("transfer asset '" + path.string() + "': read error");
  return decodeAsset(bytes, path.string());
}

}  // namespace facelight::prt
