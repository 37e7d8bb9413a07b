#include "facelight/datasets/pgm.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace facelight::datasets {
namespace {

std::vector<std::uint8_t> bytesOf(const std::string& s) { return {s.begin(), s.end()}; }

TEST(Pgm, ParsesHeaderWithComments) {
  auto r = parsePgm(bytesOf("P5\n# made by hand\n3 2\n# another\n255\nabcdef"), "mem");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->width, 3);
  EXPECT_EQ(r->height, 2);
  EXPECT_EQ(r->pixels[0], 'a');
  EXPECT_EQ(r->pixels[5], 'f');
}

TEST(Pgm, RejectsTruncatedAndMalformed) {
  auto t = parsePgm(bytesOf("P5\n3 2\n255\nabc"), "short.pgm");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("truncated"), std::string::npos);
  EXPECT_NE(t.error().message.find("short.pgm"), std::string::npos);
  EXPECT_FALSE(parsePgm(bytesOf("P2\n3 2\n255\n1 2 3 4 5 6"), "ascii").ok());
  EXPECT_FALSE(parsePgm(bytesOf("P5\n3\n"), "nohdr").ok());
  EXPECT_FALSE(parsePgm(bytesOf("P5\n3 2\n65535\nabcdefabcdef"), "16bit").ok());
  EXPECT_FALSE(parsePgm(bytesOf("P5\n-3 2\n255\nabcdef"), "neg").ok());
  EXPECT_FALSE(parsePgm({}, "empty").ok());
}

TEST(Pgm, ScalesLowMaxval) {
  auto r = parsePgm(bytesOf(std::string("P5 2 1 15\n") + char(15) + char(0)), "mem");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->pixels[0], 255);
  EXPECT_EQ(r->pixels[1], 0);
}

TEST(Pgm, WriteReadRoundTrip) {
  GrayImage img{4, 3, {}};
  for (int i = 0; i < 12; ++i) img.pixels.push_back(static_cast<std::uint8_t>(i * 20));
  const auto file = std::filesystem::temp_directory_path() / "facelight_pgm_roundtrip.pgm";
  ASSERT_TRUE(writePgm(file, img.view()).ok());
  auto back = readPgm(file);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->pixels, img.pixels);
  std::filesystem::remove(file);
  EXPECT_FALSE(readPgm(file).ok());
}

}  // namespace
}  // namespace facelight::datasets
