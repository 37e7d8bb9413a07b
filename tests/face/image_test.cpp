// Frame views (formats, stride, bad inputs) and the pre-processing options.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "facelight/face/image_convert.hpp"
#include "facelight/face/preprocess.hpp"

namespace facelight::face {
namespace {

TEST(GrayView, Gray8WithPaddedStrideIsWrappedWithoutCopy) {
  std::vector<std::uint8_t> buf(10 * 16, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 12; ++x) buf[static_cast<std::size_t>(y * 16 + x)] = static_cast<std::uint8_t>(x + 10 * y);
  cv::Mat scratch;
  auto g = grayView(ImageView{buf.data(), 12, 10, 16, PixelFormat::Gray8}, scratch);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->data, buf.data());
  EXPECT_EQ(g->step[0], 16u);
  EXPECT_EQ(g->at<std::uint8_t>(7, 11), 81);
  EXPECT_TRUE(scratch.empty());
}

TEST(GrayView, RgbAndBgrGiveTheSameLuminance) {
  // One pure-red and one pure-blue pixel: the channel order must be honoured (0.299 R, 0.114 B).
  const std::vector<std::uint8_t> rgb{255, 0, 0, 0, 0, 255, 0, 0};  // 2 pixels + 2 padding bytes
  const std::vector<std::uint8_t> bgr{0, 0, 255, 255, 0, 0, 0, 0};
  cv::Mat s1, s2;
  auto a = grayView(ImageView{rgb.data(), 2, 1, 8, PixelFormat::Rgb8}, s1);
  auto b = grayView(ImageView{bgr.data(), 2, 1, 8, PixelFormat::Bgr8}, s2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(a->at<std::uint8_t>(0, 0), 76, 1);  // red
  EXPECT_NEAR(a->at<std::uint8_t>(0, 1), 29, 1);  // blue
  EXPECT_EQ(a->at<std::uint8_t>(0, 0), b->at<std::uint8_t>(0, 0));
  EXPECT_EQ(a->at<std::uint8_t>(0, 1), b->at<std::uint8_t>(0, 1));
}

TEST(GrayView, YuyvAndNv12TakeTheLumaPlane) {
  const std::vector<std::uint8_t> yuyv{10, 128, 20, 128, 30, 128, 40, 128};
  cv::Mat s;
  auto a = grayView(ImageView{yuyv.data(), 4, 1, 8, PixelFormat::Yuyv}, s);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(a->at<std::uint8_t>(0, 0), 10);
  EXPECT_EQ(a->at<std::uint8_t>(0, 3), 40);
  const std::vector<std::uint8_t> nv12{1, 2, 3, 4, 128, 128};  // 2x2 luma + one UV pair
  cv::Mat s2;
  auto b = grayView(ImageView{nv12.data(), 2, 2, 2, PixelFormat::Nv12}, s2);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->at<std::uint8_t>(1, 1), 4);
  EXPECT_EQ(b->data, nv12.data());
}

TEST(GrayView, BadFramesAreClearErrors) {
  cv::Mat s;
  std::vector<std::uint8_t> buf(100, 0);
  auto empty = grayView(ImageView{}, s);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("no pixel data"), std::string::npos);
  auto zero = grayView(ImageView{buf.data(), 0, 10, 10, PixelFormat::Gray8}, s);
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.error().message.find("not positive"), std::string::npos);
  auto stride = grayView(ImageView{buf.data(), 10, 3, 20, PixelFormat::Rgb8}, s);  // RGB row needs 30 bytes
  ASSERT_FALSE(stride.ok());
  EXPECT_NE(stride.error().message.find("stride 20"), std::string::npos);
  auto odd = grayView(ImageView{buf.data(), 3, 2, 6, PixelFormat::Yuyv}, s);
  ASSERT_FALSE(odd.ok());
  EXPECT_NE(odd.error().message.find("even width"), std::string::npos);
  auto bogus = grayView(ImageView{buf.data(), 2, 2, 2, static_cast<PixelFormat>(99)}, s);
  ASSERT_FALSE(bogus.ok());
}

TEST(Preprocess, IdentityIsNoCopyAndNamesAreStable) {
  cv::Mat g(4, 4, CV_8U, cv::Scalar(7));
  auto r = preprocess(g, {});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->data, g.data);
  EXPECT_EQ(PreprocessOptions{}.name(), "none");
  EXPECT_EQ((PreprocessOptions{0.5, false, 2.0, 2.0}.name()), "gamma0.5+clahe2+x2");
  EXPECT_EQ((PreprocessOptions{1.0, true, 0.0, 1.0}.name()), "histeq");
}

TEST(Preprocess, GammaIsThePowerLawAndKeepsTheEnds) {
  cv::Mat g(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i) g.at<std::uint8_t>(i) = static_cast<std::uint8_t>(i);
  auto r = preprocess(g, PreprocessOptions{0.5, false, 0.0, 1.0});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->at<std::uint8_t>(0), 0);      // black stays black
  EXPECT_EQ(r->at<std::uint8_t>(255), 255);  // saturated stays saturated
  EXPECT_EQ(r->at<std::uint8_t>(64), static_cast<int>(std::lround(255 * std::sqrt(64 / 255.0))));
}

TEST(Preprocess, ResizeAndEqualiseOnBlackAndSaturatedFrames) {
  for (int v : {0, 255}) {
    cv::Mat g(6, 8, CV_8U, cv::Scalar(v));
    auto up = preprocess(g, PreprocessOptions{1.0, true, 0.0, 2.0});
    ASSERT_TRUE(up.ok());
    EXPECT_EQ(up->cols, 16);
    EXPECT_EQ(up->rows, 12);
    auto c = preprocess(g, PreprocessOptions{0.7, false, 3.0, 0.5});
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->cols, 4);
  }
}

TEST(Preprocess, BadOptionsAndImagesAreErrors) {
  cv::Mat g(4, 4, CV_8U, cv::Scalar(7));
  EXPECT_FALSE(preprocess(g, PreprocessOptions{0.0, false, 0, 1}).ok());
  EXPECT_FALSE(preprocess(g, PreprocessOptions{std::nan(""), false, 0, 1}).ok());
  EXPECT_FALSE(preprocess(g, PreprocessOptions{1.0, false, -1, 1}).ok());
  EXPECT_FALSE(preprocess(g, PreprocessOptions{1.0, false, 0, 8}).ok());
  EXPECT_FALSE(preprocess(cv::Mat(), {}).ok());
  EXPECT_FALSE(preprocess(cv::Mat(4, 4, CV_8UC3), {}).ok());
}

}  // namespace
}  // namespace facelight::face
