// render/output: a surfaceless context renders and reads back exactly; recording writes PNGs that read back the
// same; the KMS output fails with a clear error where there is no DRM device (as on the build machine).
#include "facelight/render/output.hpp"

#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <filesystem>

namespace fo = facelight::output;

namespace {
std::unique_ptr<fo::SurfacelessOutput> makeOutput(fo::SurfacelessOptions o) {
  auto r = fo::SurfacelessOutput::create(o);
  if (!r) ADD_FAILURE() << r.error().message;
  return r ? std::move(r.value()) : nullptr;
}
}  // namespace

TEST(SurfacelessOutput, ClearsAndReadsBackTopRowFirst) {
  auto out = makeOutput({64, 48, std::nullopt, true});
  ASSERT_NE(out, nullptr);
  EXPECT_FALSE(out->renderer().empty());
  ASSERT_TRUE(out->beginFrame().ok());
  glClearColor(1.0f, 0.5f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  // Paint the top 8 rows (GL rows 40..47) blue with a scissor, to check the readback's row order.
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 40, 64, 8);
  glClearColor(0, 0, 1, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  glDisable(GL_SCISSOR_TEST);
  ASSERT_TRUE(out->present().ok());
  const auto& f = out->lastFrame();
  ASSERT_EQ(f.width, 64);
  ASSERT_EQ(f.height, 48);
  auto px = [&](int x, int y, int c) { return f.pixels[(static_cast<std::size_t>(y) * 64 + x) * 4 + c]; };
  EXPECT_EQ(px(5, 0, 2), 255);  // top row blue
  EXPECT_EQ(px(5, 0, 0), 0);
  EXPECT_EQ(px(5, 47, 0), 255);  // bottom row orange
  EXPECT_NEAR(px(5, 47, 1), 128, 1);
  EXPECT_EQ(out->framesPresented(), 1u);
}

TEST(SurfacelessOutput, RecordsPngFrames) {
  const auto dir = std::filesystem::temp_directory_path() / ("facelight_output_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto out = makeOutput({32, 16, dir, false});
  ASSERT_NE(out, nullptr);
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(out->beginFrame().ok());
    glClearColor(0.2f * static_cast<float>(i), 1, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    ASSERT_TRUE(out->present().ok());
  }
  auto png = fo::readPng(dir / "frame_000001.png");
  ASSERT_TRUE(png.ok()) << png.error().message;
  EXPECT_EQ(png->pixels, out->lastFrame().pixels);
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_000000.png"));
  std::filesystem::remove_all(dir);
}

TEST(SurfacelessOutput, RejectsBadSizeAndUnwritableRecording) {
  EXPECT_FALSE(fo::SurfacelessOutput::create({0, 10, std::nullopt, true}).ok());
  EXPECT_FALSE(fo::SurfacelessOutput::create({10, -1, std::nullopt, true}).ok());
  auto out = makeOutput({8, 8, std::filesystem::path("/nonexistent/dir"), true});
  ASSERT_NE(out, nullptr);
  ASSERT_TRUE(out->beginFrame().ok());
  const auto s = out->present();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("/nonexistent/dir"), std::string::npos);
}

TEST(SurfacelessOutput, TwoOutputsCoexist) {
  auto a = makeOutput({16, 16, std::nullopt, true});
  auto b = makeOutput({8, 8, std::nullopt, true});
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_TRUE(a->beginFrame().ok());
  glClearColor(1, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  ASSERT_TRUE(b->beginFrame().ok());
  glClearColor(0, 1, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  ASSERT_TRUE(a->present().ok());
  ASSERT_TRUE(b->present().ok());
  EXPECT_EQ(a->lastFrame().pixels[0], 255);
  EXPECT_EQ(b->lastFrame().pixels[1], 255);
}

TEST(KmsOutput, FailsCleanlyWithoutADrmDevice) {
  if (std::filesystem::exists("/dev/dri")) GTEST_SKIP() << "/dev/dri exists here: this test is for headless machines";
  auto r = fo::KmsOutput::create({});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/dev/dri"), std::string::npos) << r.error().message;
}

TEST(KmsOutput, NamesAMissingDeviceNode) {
  auto r = fo::KmsOutput::create({"/nonexistent/card7", ""});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/card7"), std::string::npos) << r.error().message;
}
