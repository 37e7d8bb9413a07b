// The marker's cells sampled in a frame (marker_light.hpp): a tag rendered by tracking's planar renderer (white 255,
// black 0) at a known pose gives cells that read their printed value, in every pixel format; cells too small
// or outside the frame are skipped; the illuminance they give back through a known exposure is the one rendered.
#include "facelight/daemon/marker_light.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facelight/tracking/synthetic.hpp"

namespace facelight::daemon {
namespace {

tracking::CameraIntrinsics camera() {
  tracking::CameraIntrinsics c;
  c.width = 640;
  c.height = 360;
  c.fx = c.fy = 520;
  c.cx = 319.5;
  c.cy = 179.5;
  return c;
}

cv::Mat renderTag(const Iso3& T_cam_tag, double white = 255, double black = 0) {
  auto family = tracking::tagFamilyInfo("tag36h11");
  EXPECT_TRUE(family.ok());
  auto target = tracking::tagTarget(*family, 0, 0.16, T_cam_tag);
  EXPECT_TRUE(target.ok());
  target->texture.convertTo(target->texture, CV_8U, (white - black) / 255.0, black);
  return tracking::renderScene(camera(), {*target});
}

TEST(MarkerLight, UniformCellsReadTheirPrintInEveryFormat) {
  auto t = markerCellTemplate(tracking::singleTagLayout(0, 0.16));
  ASSERT_TRUE(t.ok()) << t.error().message;
  int white = 0, black = 0;
  for (const auto& c : t->cells) (c.white ? white : black)++;
  EXPECT_EQ(white + black, 100);  // tag36h11: 10 × 10 cells, the white ring included
  EXPECT_GT(white, 36);
  EXPECT_GT(black, 28);
  const Iso3 T = tracking::lookAtTarget(0.6, 0.5, 0.3, {0, 0}, nullptr);
  const cv::Mat gray = renderTag(T, 220, 20);
  cv::Mat bgr, rgb, yuyv;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(gray, rgb, cv::COLOR_GRAY2RGB);
  struct Case {
    ImageView view;
    double tolerance;
  };
  const std::vector<Case> cases{
      {ImageView{gray.data, gray.cols, gray.rows, gray.step[0], PixelFormat::Gray8}, 2.0},
      {ImageView{bgr.data, bgr.cols, bgr.rows, bgr.step[0], PixelFormat::Bgr8}, 2.0},
      {ImageView{rgb.data, rgb.cols, rgb.rows, rgb.step[0], PixelFormat::Rgb8}, 2.0},
  };
  for (const auto& c : cases) {
    const auto cells = sampleMarkerCells(c.view, camera(), T, *t);
    ASSERT_GT(cells.size(), 16u) << toString(c.view.format);
    for (const auto& s : cells)
      for (double v : s.codes) EXPECT_NEAR(v, s.white ? 220 : 20, c.tolerance) << toString(c.view.format);
  }
  // YUYV of a grey picture: Y' = 16 + 219·v/255 and neutral chroma, converted back as the renderer does.
  std::vector<std::uint8_t> packed(static_cast<std::size_t>(gray.cols * gray.rows * 2));
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x) {
      packed[static_cast<std::size_t>((y * gray.cols + x) * 2)] =
          static_cast<std::uint8_t>(std::lround(16 + 219.0 * gray.at<std::uint8_t>(y, x) / 255));
      packed[static_cast<std::size_t>((y * gray.cols + x) * 2 + 1)] = 128;
    }
  const ImageView yv{packed.data(), gray.cols, gray.rows, static_cast<std::size_t>(gray.cols * 2), PixelFormat::Yuyv};
  const auto cells = sampleMarkerCells(yv, camera(), T, *t);
  ASSERT_GT(cells.size(), 16u);
  for (const auto& s : cells)
    for (double v : s.codes) EXPECT_NEAR(v, s.white ? 220 : 20, 2.0);
}

TEST(MarkerLight, FarOrOutsideCellsAreSkipped) {
  auto t = markerCellTemplate(tracking::singleTagLayout(0, 0.16));
  ASSERT_TRUE(t.ok());
  const cv::Mat far = renderTag(tracking::lookAtTarget(12.0, 0.0));
  const ImageView v{far.data, far.cols, far.rows, far.step[0], PixelFormat::Gray8};
  EXPECT_TRUE(sampleMarkerCells(v, camera(), tracking::lookAtTarget(12.0, 0.0), *t).empty());  // 7-px tag
  Iso3 aside = tracking::lookAtTarget(0.6, 0.0);
  aside.translation().x() += 5.0;  // far outside the frame
  EXPECT_TRUE(sampleMarkerCells(v, camera(), aside, *t).empty());
  EXPECT_TRUE(sampleMarkerCells(ImageView{}, camera(), aside, *t).empty());
}

TEST(MarkerLight, TheCellsGiveBackTheRenderedIlluminance) {
  auto t = markerCellTemplate(tracking::singleTagLayout(0, 0.16));
  ASSERT_TRUE(t.ok());
  // A gamma-2.2 camera, 0.2 ms at gain 1, f/2.2, C = 1: the print (0.85 / 0.04) under 30 klux.
  photometry::PixelEncoding enc;
  enc.response = *photometry::CameraResponse::gamma(2.2);
  photometry::Exposure e;
  e.exposure_s = 2e-4;
  e.fNumber = 2.2;
  const photometry::SensorCalibration C{1.0};
  auto code = [&](double rho) { return photometry::codeFromLuminance(rho * 30000 / kPi, enc, e, C)->code; };
  const Iso3 T = tracking::lookAtTarget(0.8, 0.6);
  const cv::Mat img = renderTag(T, code(0.85), code(0.04));
  const ImageView v{img.data, img.cols, img.rows, img.step[0], PixelFormat::Gray8};
  auto m = photometry::markerIlluminance(sampleMarkerCells(v, camera(), T, *t), enc, e, C, {});
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_NEAR(m->luminous_lux, 30000, 0.02 * 30000);  // 8-bit rounding of the two prints' codes
}

}  // namespace
}  // namespace facelight::daemon
