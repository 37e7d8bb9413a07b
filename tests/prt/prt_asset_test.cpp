// render/prt asset format: exact round trip; every truncation, every flipped byte, wrong magic/version rejected.
#include "facelight/render/prt_asset.hpp"

#include <gtest/gtest.h>

#include <filesystem>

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
  copy[8] = 2;
  EXPECT_NE(fp::decodeAsset(copy, "v").error().message.find("version 2"), std::string::npos);
  auto missing = fp::readAsset("/nonexistent/x.flprt");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/x.flprt"), std::string::npos);
  fp::PrtAsset bad = smallAsset(fp::TransferKind::Shadowed);
  bad.transfer.coeffs.pop_back();
  EXPECT_FALSE(fp::encodeAsset(bad).ok());
}
