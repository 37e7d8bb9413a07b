// render/prt asset format: exact round trip of versions 1 and 2; every truncation, every flipped byte, wrong
// magic/version rejected; version 1 stays what it was (a v1 asset is written as v1; the shipped ones read); an unknown
// version is refused naming the versions known.
#include "facelight/render/prt_asset.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "facelight/render/procedural.hpp"

namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::Vec3f;

namespace {
fp::PrtAsset smallAsset(fp::TransferKind kind) {
  fp::PrtAsset a;
  a.mesh = fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  fp::BakeSettings s;
  s.kind = kind;
  s.samples = 16;
  s.maxBand = 1;
  auto t = fp::bakeTransfer(a.mesh, s);
  EXPECT_TRUE(t.ok());
  a.transfer = *t;
  return a;
}
}  // namespace

TEST(PrtAsset, RoundTripIsExact) {
  for (auto kind : {fp::TransferKind::Shadowed, fp::TransferKind::Interreflected}) {
    const auto a = smallAsset(kind);
    const auto path = std::filesystem::temp_directory_path() / ("facelight_asset_" + std::to_string(::getpid()));
    ASSERT_TRUE(fp::writeAsset(a, path).ok());
    auto b = fp::readAsset(path);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->mesh.positions, a.mesh.positions);
    EXPECT_EQ(b->mesh.normals, a.mesh.normals);
    EXPECT_EQ(b->mesh.indices, a.mesh.indices);
    EXPECT_EQ(b->mesh.albedo, a.mesh.albedo);
    EXPECT_EQ(b->transfer.coeffs, a.transfer.coeffs);
    EXPECT_EQ(b->transfer.kind, kind);
    EXPECT_EQ(b->transfer.channels, a.transfer.channels);
    EXPECT_EQ(b->transfer.samples, a.transfer.samples);
    EXPECT_EQ(b->transfer.seed, a.transfer.seed);
    EXPECT_EQ(b->transfer.bounces, a.transfer.bounces);
    std::filesystem::remove(path);
  }
}

TEST(PrtAsset, EveryTruncationIsRejected) {
  auto bytes = fp::encodeAsset(smallAsset(fp::TransferKind::Shadowed));
  ASSERT_TRUE(bytes.ok());
  for (std::size_t n = 0; n < bytes->size(); ++n) {
    auto r = fp::decodeAsset(std::span(bytes->data(), n), "cut");
    ASSERT_FALSE(r.ok()) << n;
    ASSERT_NE(r.error().message.find("truncated"), std::string::npos) << n << ": " << r.error().message;
  }
  bytes->push_back(0);
  auto r = fp::decodeAsset(*bytes, "long");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("unexpected bytes"), std::string::npos);
}

TEST(PrtAsset, EveryFlippedByteIsRejected) {
  auto bytes = fp::encodeAsset(smallAsset(fp::TransferKind::Shadowed));
  ASSERT_TRUE(bytes.ok());
  for (std::size_t i = 0; i < bytes->size(); ++i) {
    auto copy = *bytes;
    copy[i] ^= 0x10;
    auto r = fp::decodeAsset(copy, "flip");
    ASSERT_FALSE(r.ok()) << "byte " << i;
    ASSERT_NE(r.error().message.find("'flip'"), std::string::npos);
  }
}

TEST(PrtAsset, NamedErrors) {
  auto bytes = fp::encodeAsset(smallAsset(fp::TransferKind::Shadowed));
  ASSERT_TRUE(bytes.ok());
  auto copy = *bytes;
  copy[0] = 'X';
  EXPECT_NE(fp::decodeAsset(copy, "m").error().message.find("bad magic"), std::string::npos);
  copy = *bytes;
  copy[8] = 3;
  EXPECT_NE(fp::decodeAsset(copy, "v").error().message.find("version 3 is not supported"), std::string::npos);
  copy[8] = 2;  // a version-1 file labelled 2: its header is not a version-2 header
  EXPECT_NE(fp::decodeAsset(copy, "v").error().message.find("header size 80 is not 128"), std::string::npos);
  auto missing = fp::readAsset("/nonexistent/x.flprt");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/x.flprt"), std::string::npos);
  fp::PrtAsset bad = smallAsset(fp::TransferKind::Shadowed);
  bad.transfer.coeffs.pop_back();
  EXPECT_FALSE(fp::encodeAsset(bad).ok());
}

namespace {
/// A version-2 asset: uvs, vertex colours, a 5x3 texture with its mips, a name, 3-channel transfer without the
/// receiver's albedo.
fp::PrtAsset scanAsset() {
  fp::PrtAsset a;
  a.mesh = fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  a.mesh.name = "amphora 12 \xc3\xa9";  // UTF-8
  for (std::size_t i = 0; i < a.mesh.vertexCount(); ++i) {
    a.mesh.uvs.emplace_back(0.1f * static_cast<float>(i), 0.5f);
    a.mesh.colours.emplace_back(0.5f, 0.25f, static_cast<float>(i) / 30.0f);
  }
  fp::BakeSettings s;
  s.kind = fp::TransferKind::Interreflected;
  s.samples = 16;
  s.maxBand = 1;
  s.excludeReceiverAlbedo = true;
  a.transfer = fp::bakeTransfer(a.mesh, s).value();
  fm::TextureImage t;
  t.width = 5;
  t.height = 3;
  for (int i = 0; i < 45; ++i) t.rgb.push_back(static_cast<std::uint8_t>(i * 5));
  a.texture = fm::buildMips(t, false);
  return a;
}
}  // namespace

TEST(PrtAssetV2, RoundTripIsExact) {
  const auto a = scanAsset();
  EXPECT_EQ(fp::minimumVersion(a), 2u);
  const auto path = std::filesystem::temp_directory_path() / ("facelight_asset_v2_" + std::to_string(::getpid()));
  ASSERT_TRUE(fp::writeAsset(a, path).ok());
  auto b = fp::readAsset(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->version, 2u);
  EXPECT_EQ(b->mesh.name, a.mesh.name);
  EXPECT_EQ(b->mesh.positions, a.mesh.positions);
  EXPECT_EQ(b->mesh.normals, a.mesh.normals);
  EXPECT_EQ(b->mesh.indices, a.mesh.indices);
  EXPECT_EQ(b->mesh.uvs, a.mesh.uvs);
  EXPECT_EQ(b->mesh.colours, a.mesh.colours);
  EXPECT_EQ(b->mesh.albedo, a.mesh.albedo);
  EXPECT_EQ(b->transfer.coeffs, a.transfer.coeffs);
  EXPECT_EQ(b->transfer.channels, 3);
  EXPECT_FALSE(b->transfer.receiverAlbedoIncluded);
  ASSERT_EQ(b->texture.levels.size(), 3u);  // 5x3, 2x1, 1x1
  EXPECT_FALSE(b->texture.repeat);
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_EQ(b->texture.levels[l].width, a.texture.levels[l].width);
    EXPECT_EQ(b->texture.levels[l].height, a.texture.levels[l].height);
    EXPECT_EQ(b->texture.levels[l].rgb, a.texture.levels[l].rgb);
  }
  // Without the optional parts (a name only; one-channel transfer): version 2 still round-trips.
  fp::PrtAsset plain = smallAsset(fp::TransferKind::Shadowed);
  plain.mesh.name = "plain";
  auto bytes = fp::encodeAsset(plain, 2);
  ASSERT_TRUE(bytes.ok());
  auto c = fp::decodeAsset(*bytes, "mem");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->mesh.name, "plain");
  EXPECT_TRUE(c->mesh.uvs.empty() && c->mesh.colours.empty() && c->texture.empty());
}

TEST(PrtAssetV2, EveryTruncationAndEveryFlippedByteIsRejected) {
  auto bytes = fp::encodeAsset(scanAsset(), 2);
  ASSERT_TRUE(bytes.ok());
  for (std::size_t n = 0; n < bytes->size(); ++n) {
    auto r = fp::decodeAsset(std::span(bytes->data(), n), "cut");
    ASSERT_FALSE(r.ok()) << n;
    ASSERT_NE(r.error().message.find("truncated"), std::string::npos) << n << ": " << r.error().message;
  }
  for (std::size_t i = 0; i < bytes->size(); ++i) {
    auto copy = *bytes;
    copy[i] ^= 0x10;
    auto r = fp::decodeAsset(copy, "flip");
    ASSERT_FALSE(r.ok()) << "byte " << i;
  }
  auto longer = *bytes;
  longer.push_back(0);
  EXPECT_NE(fp::decodeAsset(longer, "long").error().message.find("unexpected bytes"), std::string::npos);
}

TEST(PrtAssetV2, VersionOneStaysVersionOneAndTheShippedAssetsRead) {
  const auto v1 = smallAsset(fp::TransferKind::Shadowed);
  EXPECT_EQ(fp::minimumVersion(v1), 1u);
  auto bytes = fp::encodeAsset(v1);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ((*bytes)[8], 1);
  EXPECT_EQ(bytes->size(), fp::kAssetHeaderBytes + 12 * 2 * v1.mesh.vertexCount() + 4 * v1.mesh.indices.size() +
                               4 * v1.transfer.coeffs.size());
  EXPECT_EQ(fp::decodeAsset(*bytes, "v1")->version, 1u);
  // What only version 2 carries is refused by version 1.
  EXPECT_FALSE(fp::encodeAsset(scanAsset(), 1).ok());
  EXPECT_FALSE(fp::encodeAsset(v1, 7).ok());
  for (const char* m : {"arch", "column_drum", "wall_stretch"}) {
    const auto path = std::filesystem::path(FACELIGHT_SOURCE_DIR) / "assets" / "models" / (std::string(m) + ".flprt");
    auto a = fp::readAsset(path);
    ASSERT_TRUE(a.ok()) << a.error().message;
    EXPECT_EQ(a->version, 1u);
    EXPECT_EQ(a->mesh.name, m);
    auto again = fp::encodeAsset(*a);
    ASSERT_TRUE(again.ok());
    std::ifstream f(path, std::ios::binary);
    const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(*again == file) << m << ": re-encoding a shipped asset changes its bytes";
  }
}

TEST(PrtAssetV2, AnUnknownVersionIsRefusedNamingTheKnownOnes) {
  for (std::uint32_t v : {0u, 3u, 1000u}) {
    auto bytes = fp::encodeAsset(scanAsset(), 2);
    ASSERT_TRUE(bytes.ok());
    std::memcpy(bytes->data() + 8, &v, 4);
    auto r = fp::decodeAsset(*bytes, "future.flprt");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("'future.flprt': version " + std::to_string(v) + " is not supported"),
              std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find("knows versions 1 and 2"), std::string::npos);
  }
}

TEST(PrtAssetV2, NamedErrorsOfTheNewFields) {
  const auto good = fp::encodeAsset(scanAsset(), 2).value();
  auto withField = [&](std::size_t off, std::uint32_t value) {
    auto c = good;
    std::memcpy(c.data() + off, &value, 4);
    // Re-seal the checksum so the field's own check is what speaks.
    std::uint64_t h = 0xcbf29ce484222325ULL;
    auto fnv = [&](std::size_t a, std::size_t b) {
      for (std::size_t i = a; i < b; ++i) {
        h ^= c[i];
        h *= 0x100000001b3ULL;
      }
    };
    fnv(0, 72);
    fnv(80, c.size());
    std::memcpy(c.data() + 72, &h, 8);
    auto r = fp::decodeAsset(c, "f");
    return r.ok() ? std::string("(read)") : r.error().message;
  };
  EXPECT_NE(withField(80, 0xffu).find("unknown flag bits"), std::string::npos);
  EXPECT_NE(withField(80, 0x7u & ~1u).find("a texture without uvs"), std::string::npos);
  EXPECT_NE(withField(100, 9).find("unknown texture format 9"), std::string::npos);
  EXPECT_NE(withField(104, 5).find("unknown texture wrap"), std::string::npos);
  EXPECT_NE(withField(88, 40).find("texture levels"), std::string::npos);
  EXPECT_NE(withField(92, 20000).find("texture size"), std::string::npos);
  EXPECT_NE(withField(84, 5000).find("name of 5000 bytes"), std::string::npos);
  EXPECT_NE(withField(112, 1).find("reserved header byte"), std::string::npos);
}

TEST(PrtAssetV2, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  const auto dir = std::filesystem::temp_directory_path() / ("facelight_asset_w_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "find.flprt";
  { std::ofstream(path) << "old"; }
  fp::PrtAsset bad = scanAsset();
  bad.transfer.coeffs.pop_back();
  EXPECT_FALSE(fp::writeAsset(bad, path).ok());
  std::ifstream f(path);
  std::string s;
  f >> s;
  EXPECT_EQ(s, "old");
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  EXPECT_FALSE(fp::writeAsset(scanAsset(), dir / "no" / "such" / "dir.flprt").ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
  std::filesystem::remove_all(dir);
}
