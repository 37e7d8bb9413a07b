// The snapshot's drawing (snapshot.hpp), against closed forms: a sphere under one light with no ambient is brightest
// where its normal is the light (the pixel (l_x, l_y) of the disc) and dark where n·l ≤ 0; under the constant
// ambient alone it is uniform; the SH's linear band tilts it towards +x. The caption says what the result says.
#include "facelight/daemon/snapshot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

using namespace facelight;
using namespace facelight::daemon;

namespace {

LightEstimate oneLight(const Vec3& towards, double intensity = 1.0) {
  LightEstimate e;
  e.valid = true;
  DirectionalLight l;
  l.direction = towards.normalized();
  l.intensity = intensity;
  l.confidence = 0.8;
  e.lights.push_back(l);
  return e;
}

// The disc pixel whose outward normal is n (the half facing the camera: n_z < 0).
cv::Point pixelOf(const Vec3& n, int d) {
  const double r = d / 2.0;
  return {static_cast<int>(std::floor(r + n.x() * r)), static_cast<int>(std::floor(r + n.y() * r))};
}

TEST(Snapshot, ASphereUnderOneLightIsBrightestWhereItsNormalIsTheLight) {
  const int d = 101;
  for (const Vec3& l : {Vec3(0, 0, -1), Vec3(0.5, -0.3, -0.8), Vec3(-0.7, 0.2, -0.6)}) {
    const cv::Mat s = lightSphere(oneLight(l), d);
    ASSERT_EQ(s.rows, d);
    ASSERT_EQ(s.type(), CV_8UC1);
    double maxVal = 0;
    cv::minMaxLoc(s, nullptr, &maxVal);
    EXPECT_EQ(maxVal, 235);
    // The peak is flat to 8 bits over a few pixels: its centroid.
    const cv::Moments m = cv::moments(s == 235, true);
    ASSERT_GT(m.m00, 0);
    const cv::Point want = pixelOf(l.normalized(), d);
    EXPECT_NEAR(m.m10 / m.m00, want.x + 0.5, 2.0) << "light " << l.transpose();
    EXPECT_NEAR(m.m01 / m.m00, want.y + 0.5, 2.0) << "light " << l.transpose();
    // The point of the disc facing away from the light's image-plane direction is in its attached shadow.
    if (l.head<2>().norm() > 0.5) {
      const Vec3 away(-l.x() * 0.95 / l.head<2>().norm(), -l.y() * 0.95 / l.head<2>().norm(), -0.3);
      const cv::Point p = pixelOf(away.normalized(), d);
      EXPECT_EQ(s.at<std::uint8_t>(p), 0) << "light " << l.transpose();
    }
  }
  // Outside the disc: nothing drawn.
  const cv::Mat s = lightSphere(oneLight({0, 0, -1}), d);
  EXPECT_EQ(s.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(s.at<std::uint8_t>(d - 1, d - 1), 0);
}

TEST(Snapshot, TheAmbientAloneLightsTheSphereEvenlyAndItsLinearBandTiltsIt) {
  LightEstimate e;
  e.valid = true;
  for (auto& ch : e.ambient.channel) ch[0] = 1.0;
  const int d = 64;
  const cv::Mat s = lightSphere(e, d);
  const cv::Point c(d / 2, d / 2);
  EXPECT_EQ(s.at<std::uint8_t>(c), 235);
  EXPECT_EQ(s.at<std::uint8_t>(c.y, 5), 235);
  EXPECT_EQ(s.at<std::uint8_t>(c.y, d - 6), 235);
  // Y_1,1 = −√(3/4π)·x (Condon–Shortley, conventions.hpp): a negative coefficient brings more light from +x, so the
  // right of the disc is brighter than the left.
  for (auto& ch : e.ambient.channel) ch[3] = -0.5;
  const cv::Mat tilted = lightSphere(e, d);
  EXPECT_GT(tilted.at<std::uint8_t>(c.y, d - 6), tilted.at<std::uint8_t>(c.y, 5));
}

TEST(Snapshot, NoEstimateDrawsNoSphere) {
  LightEstimate invalid;
  EXPECT_TRUE(lightSphere(invalid, 64).empty());
  EXPECT_TRUE(lightSphere(oneLight({0, 0, -1}), 4).empty());
  LightEstimate dark;  // valid, but nothing lights it: drawn black, never NaN
  dark.valid = true;
  const cv::Mat s = lightSphere(dark, 32);
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(cv::countNonZero(s), 0);
}

TEST(Snapshot, TheCaptionSaysWhatTheFrontPathFound) {
  FrontResult r;
  EXPECT_EQ(snapshotCaption(r), "no face");
  r.faceFound = true;
  r.front.failure = "no direction explains the shading";
  EXPECT_EQ(snapshotCaption(r), "no light: no direction explains the shading");
  r.front = oneLight(cameraFromAzimuthElevation(degToRad(30), degToRad(-12.5)));
  EXPECT_EQ(snapshotCaption(r), "light az +30.0 el -12.5 conf 0.80");
  r.front.overcast = true;
  EXPECT_EQ(snapshotCaption(r), "overcast");
}

TEST(Snapshot, TheFrameIsDrawnWithItsFaceAndTheLitSphere) {
  cv::Mat gray(240, 320, CV_8UC1, cv::Scalar(90));
  const ImageView view{gray.data, gray.cols, gray.rows, gray.step[0], PixelFormat::Gray8};
  FrontResult r;
  r.faceFound = true;
  FaceObservation f;
  f.box = {100, 60, 80, 100};
  f.landmarks = {Vec2(140, 110)};
  r.face = f;
  r.front = oneLight({0.6, 0, -0.8});
  auto out = drawFrontSnapshot(view, r);
  ASSERT_TRUE(out.ok()) << out.error().message;
  ASSERT_EQ(out->size(), cv::Size(320, 240));
  ASSERT_EQ(out->type(), CV_8UC3);
  // The picture itself, untouched away from the drawing.
  EXPECT_EQ(out->at<cv::Vec3b>(150, 40), cv::Vec3b(90, 90, 90));
  // The box in green, the landmark in yellow.
  const cv::Vec3b edge = out->at<cv::Vec3b>(110, 100);
  EXPECT_GT(edge[1], 200);
  EXPECT_LT(edge[0], 100);
  const cv::Vec3b mark = out->at<cv::Vec3b>(110, 140);
  EXPECT_GT(mark[2], 200);
  EXPECT_LT(mark[0], 50);
  // The sphere (diameter 60) in the top-right corner: its lit side (the light is to the camera's right) brighter
  // than its far side.
  const int d = 60, x0 = 320 - d - 2, y0 = 2;
  const cv::Vec3b lit = out->at<cv::Vec3b>(y0 + d / 2 + 8, x0 + d - 12),
                  dark = out->at<cv::Vec3b>(y0 + d / 2 + 8, x0 + 8);
  EXPECT_GT(lit[0], 150);
  EXPECT_LT(dark[0], 40);
  // A view that is not a picture is refused, not drawn.
  ImageView bad = view;
  bad.stride = 10;
  EXPECT_FALSE(drawFrontSnapshot(bad, r).ok());
}

}  // namespace
