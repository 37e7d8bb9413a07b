// facelight-calibrate as a program, end to end on a synthetic recording: chessboard views of a known camera
// rendered by the tracking renderer, written as GREY frames with the recording writer (each view held for several
// frames, as a person holding a board still would), replayed by the tool, calibrated, written as YAML.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "calibration_scene.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "facelight/tracking/calibration.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace facelight::tracking {
namespace {

namespace fs = std::filesystem;
namespace rec = facelight::drivers::recording;

struct RunResult {
  int status = -1;
  std::string output;
};

RunResult run(const std::string& args) {
  RunResult r;
  const std::string cmd = std::string(FACELIGHT_CALIBRATE_TOOL) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  r.status = pclose(p);
  return r;
}

fs::path scratchDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("facelight_calibrate_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Writes `repeats` frames of every view, 33 ms apart, as one "back" stream.
void writeSession(const fs::path& file, const CameraIntrinsics& cam, const ChessboardSpec& board, int repeats) {
  auto sink = rec::openFileSink(file.string());
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  auto writer = rec::RecordingWriter::create(std::move(sink).value());
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  RenderSettings rs;
  rs.supersample = 8;
  std::uint32_t seq = 0;
  for (const Iso3& pose : testing::calibrationBoardPoses(cam)) {
    const cv::Mat img = renderScene(cam, {chessboardTarget(board.cols, board.rows, board.square_m, pose)}, rs);
    ASSERT_TRUE(img.isContinuous());
    for (int k = 0; k < repeats; ++k, ++seq) {
      drivers::FrameInfo info;
      info.stream = "back";
      info.format = rec::rawFormat(drivers::fourcc::kGrey, cam.width, cam.height);
      info.sequence = seq;
      info.stamp = Timestamp{std::chrono::milliseconds(1000 + 33 * static_cast<int>(seq))};
      const drivers::FramePlane plane{img.data, img.total(), static_cast<std::uint32_t>(img.step[0]), -1, 0};
      ASSERT_TRUE((*writer)->writeFrame(info, std::span<const drivers::FramePlane>(&plane, 1)).ok());
    }
  }
}

TEST(CalibrateTool, RecordingOfSyntheticViewsGivesTheCamera) {
  const CameraIntrinsics truth = testing::calibrationTruth();
  const ChessboardSpec board{9, 6, 0.03};
  const fs::path dir = scratchDir("rec");
  const fs::path file = dir / "session.flrec", yaml = dir / "back.yaml";
  writeSession(file, truth, board, 3);

  const RunResult r = run("--recording " + file.string() +
                          " --stream back --every 1 --min-shift 5 --cols 9 --rows 6 "
                          "--square 0.03 --zero-tangent --out " +
                          yaml.string());
  ASSERT_EQ(r.status, 0) << r.output;
  // 30 frames, every one searched, the board in all, 10 distinct views: the 20 repeats are near-duplicates.
  EXPECT_NE(r.output.find("30 frames, 30 searched, board in 30, 10 views kept (20 near-duplicates skipped)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("RMS reprojection over 10 views"), std::string::npos) << r.output;

  std::ifstream in(yaml);
  std::stringstream ss;
  ss << in.rdbuf();
  Result<CameraIntrinsics> cam = parseCalibrationYaml(ss.str(), yaml.string());
  ASSERT_TRUE(cam.ok()) << cam.error().message << "\n" << r.output;
  EXPECT_EQ(cam->width, 640);
  EXPECT_EQ(cam->height, 480);
  EXPECT_NEAR(cam->fx, truth.fx, 0.002 * truth.fx);
  EXPECT_NEAR(cam->fy, truth.fy, 0.002 * truth.fy);
  EXPECT_NEAR(cam->cx, truth.cx, 1.0);
  EXPECT_NEAR(cam->cy, truth.cy, 1.0);
  ASSERT_GE(cam->distortion.size(), 2u);
  EXPECT_NEAR(cam->distortion[0], truth.distortion[0], 0.01);
  EXPECT_LT(testing::fieldProjectionError(*cam, truth), 0.6);
  fs::remove_all(dir);
}

TEST(CalibrateTool, MissingDeviceFailsWithAClearError) {
  const RunResult r = run("--device /dev/video-facelight-absent --out /dev/null");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("cannot start /dev/video-facelight-absent"), std::string::npos) << r.output;
}

TEST(CalibrateTool, ExactlyOneInputIsRequired) {
  const RunResult none = run("--out /dev/null");
  EXPECT_NE(none.status, 0);
  EXPECT_NE(none.output.find("exactly one of"), std::string::npos) << none.output;
  const RunResult two = run("--images /tmp --recording /tmp/x.flrec");
  EXPECT_NE(two.status, 0);
}

}  // namespace
}  // namespace facelight::tracking
