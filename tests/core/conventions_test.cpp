#include "facelight/core/conventions.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "facelight/core/image.hpp"

namespace facelight {
namespace {

TEST(Conventions, CameraAzimuthElevationRoundTrip) {
  // Azimuth 0, elevation 0 looks at the camera (−z); positive azimuth is the image's left (−x); up is −y.
  EXPECT_NEAR((cameraFromAzimuthElevation(0, 0) - Vec3(0, 0, -1)).norm(), 0, 1e-15);
  EXPECT_NEAR((cameraFromAzimuthElevation(kPi / 2, 0) - Vec3(-1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((cameraFromAzimuthElevation(0, kPi / 2) - Vec3(0, -1, 0)).norm(), 0, 1e-15);
  for (double az = -170; az <= 180; az += 10) {
    for (double el = -80; el <= 80; el += 20) {
      const auto ae = azimuthElevationFromCamera(cameraFromAzimuthElevation(degToRad(az), degToRad(el)));
      EXPECT_NEAR(radToDeg(ae.azimuth), az, 1e-9);
      EXPECT_NEAR(radToDeg(ae.elevation), el, 1e-9);
    }
  }
  // Straight up: the azimuth is undefined and reported as 0, never NaN.
  const auto up = azimuthElevationFromCamera(Vec3(0, -1, 0));
  EXPECT_EQ(up.azimuth, 0.0);
  EXPECT_NEAR(up.elevation, kPi / 2, 1e-15);
}

TEST(Conventions, EnuAzimuthZenith) {
  // North is +y, east +x; azimuth is clockwise from north.
  EXPECT_NEAR((enuFromAzimuthZenith(0, kPi / 2) - Vec3(0, 1, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((enuFromAzimuthZenith(kPi / 2, kPi / 2) - Vec3(1, 0, 0)).norm(), 0, 1e-15);
  const auto az = azimuthZenithFromEnu(Vec3(-1, 0, 0));
  EXPECT_NEAR(az.azimuth, 1.5 * kPi, 1e-15);
  const auto zen = azimuthZenithFromEnu(Vec3(0, 0, 1));
  EXPECT_EQ(zen.azimuth, 0.0);
  EXPECT_EQ(zen.zenith, 0.0);
  // Just west of north wraps to just under 2π, never to a negative angle or to 2π itself.
  const auto wrap = azimuthZenithFromEnu(Vec3(-1e-12, 1, 0));
  EXPECT_GE(wrap.azimuth, 0.0);
  EXPECT_LT(wrap.azimuth, 2 * kPi);
}

TEST(Conventions, AngleBetweenIsAccurateNearZeroAndPi) {
  const Vec3 a(1, 0, 0);
  EXPECT_NEAR(angleBetween(a, Vec3(1, 1e-9, 0)), 1e-9, 1e-20);  // acos(dot) would give 0 here
  EXPECT_NEAR(angleBetween(a, Vec3(-1, 1e-9, 0)), kPi - 1e-9, 1e-15);
}

TEST(Conventions, ShIndex) {
  EXPECT_EQ(shIndex(0, 0), 0);
  EXPECT_EQ(shIndex(1, -1), 1);
  EXPECT_EQ(shIndex(2, 2), 8);
  EXPECT_EQ(shCount(2), 9);
  EXPECT_EQ(shCount(7), 64);
}

TEST(Image, ValidateRejectsBadViews) {
  std::vector<std::uint8_t> px(64 * 48 * 3);
  ImageView v{px.data(), 64, 48, 64 * 3, PixelFormat::Rgb8};
  EXPECT_TRUE(v.validate().ok());
  auto bad = v;
  bad.stride = 100;
  EXPECT_FALSE(bad.validate().ok());
  EXPECT_NE(bad.validate().error().message.find("stride"), std::string::npos);
  bad = v;
  bad.data = nullptr;
  EXPECT_FALSE(bad.validate().ok());
  bad = v;
  bad.width = 0;
  EXPECT_FALSE(bad.validate().ok());
  ImageView yuyv{px.data(), 63, 48, 128, PixelFormat::Yuyv};
  EXPECT_FALSE(yuyv.validate().ok());
}

}  // namespace
}  // namespace facelight
