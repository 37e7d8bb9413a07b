#include "facelight/datasets/yaleb.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "facelight/datasets/pgm.hpp"

namespace facelight::datasets {
namespace {

const std::filesystem::path kDev = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data" / "yaleb-dev";

TEST(YaleName, Parses) {
  auto a = parseYaleName("x/yaleB01_P00A+050E-20.pgm");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->subject, "yaleB01");
  EXPECT_EQ(a->azimuth_deg, 50);
  EXPECT_EQ(a->elevation_deg, -20);
  auto b = parseYaleName("yaleB19_P00A-130E+20.pgm");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->azimuth_deg, -130);
  EXPECT_EQ(b->elevation_deg, 20);
  // Positive azimuth lights the image's left side: −x in the camera frame.
  EXPECT_LT(a->lightDirection().x(), -0.5);
  EXPECT_FALSE(parseYaleName("yaleB01_P00_Ambient.pgm"));
  EXPECT_FALSE(parseYaleName("yaleB01_P00A+050E-20.pgm.bad"));
  EXPECT_FALSE(parseYaleName("yaleB01_P00A+05xE-20.pgm"));
}

TEST(YaleDataset, MissingFolderIsAClearError) {
  auto r = scanYaleDataset("/nonexistent/yaleb");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no such folder"), std::string::npos);
}

TEST(YaleDataset, DevSetHasEveryImageAndTheFlaggedOnes) {
  if (!std::filesystem::exists(kDev)) GTEST_SKIP() << "shared data absent: " << kDev;
  auto ds = scanYaleDataset(kDev);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  EXPECT_EQ(ds->subjects.size(), 18u);
  EXPECT_EQ(ds->imageCount() + ds->badCount(), 18u * 64u);
  EXPECT_EQ(ds->badCount(), 18u);
  for (const auto& s : ds->subjects) {
    ASSERT_TRUE(s.ambient) << s.name;
    // Every ambient image is readable, including the 640x480 ones with a '#' comment in the header.
    auto amb = readPgm(*s.ambient);
    ASSERT_TRUE(amb.ok()) << amb.error().message;
    EXPECT_TRUE((amb->width == 168 && amb->height == 192) || (amb->width == 640 && amb->height == 480));
  }
}

}  // namespace
}  // namespace facelight::datasets

namespace facelight::datasets {
namespace {

// The convention is checked on the data itself: a flash at azimuth +70° must light the half of the image that
// cameraFromAzimuthElevation says (x < 0 → the image's left).
TEST(YaleDataset, AzimuthSignMatchesTheImages) {
  const auto file = kDev / "yaleB01" / "yaleB01_P00A+070E+00.pgm";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "shared data absent: " << file;
  auto img = readPgm(file);
  ASSERT_TRUE(img.ok()) << img.error().message;
  double left = 0, right = 0;
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) (x < img->width / 2 ? left : right) += img->pixels[y * img->width + x];
  const auto parsed = parseYaleName(file);
  ASSERT_TRUE(parsed);
  EXPECT_LT(parsed->lightDirection().x(), 0);
  EXPECT_GT(left, 3 * right);
}

}  // namespace
}  // namespace facelight::datasets
