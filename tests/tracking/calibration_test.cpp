#include "facelight/tracking/calibration.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "facelight/tracking/synthetic.hpp"

namespace facelight::tracking {
namespace {

CameraIntrinsics trueCamera() {
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = 600;
  c.fy = 606;
  c.cx = 326.5;
  c.cy = 234.0;
  c.distortion = {-0.22, 0.06, 0.0, 0.0, 0.0};  // radial only: tangential terms trade off against cx, cy
  return c;
}

std::vector<Iso3> boardPoses(const CameraIntrinsics& cam) {
  // Varied tilts (Zhang 2000 §3.3: views must not be parallel), and boards pushed towards the image corners so the
  // radial terms are seen where they are large.
  std::vector<Iso3> poses;
  const double tilts[][3] = {{0, 0, 0},   {25, 0, 5},    {-25, 0, -5},   {0, 25, 10},   {0, -25, -10},
                             {20, 20, 0}, {-20, 20, 15}, {20, -20, -15}, {-20, -20, 0}, {30, 10, 30}};
  const double offsets[][2] = {{0, 0},   {-120, -85}, {120, -85}, {-120, 85}, {120, 85},
                               {0, -90}, {0, 90},     {-125, 0},  {125, 0},   {40, 30}};
  for (int i = 0; i < 10; ++i) {
    Iso3 p = lookAtTarget(0.6, degToRad(tilts[i][0]), degToRad(tilts[i][2]), Vec2(offsets[i][0], offsets[i][1]), &cam);
    p.linear() = p.linear() * Eigen::AngleAxisd(degToRad(tilts[i][1]), Vec3::UnitY()).toRotationMatrix();
    poses.push_back(p);
  }
  return poses;
}

TEST(Calibration, RecoversIntrinsicsFromSyntheticChessboards) {
  const CameraIntrinsics truth = trueCamera();
  const ChessboardSpec board{9, 6, 0.03};
  std::vector<BoardView> views;
  RenderSettings rs;
  rs.supersample = 2;
  for (const Iso3& pose : boardPoses(truth)) {
    const cv::Mat img = renderScene(truth, {chessboardTarget(board.cols, board.rows, board.square_m, pose)}, rs);
    Result<std::vector<Vec2>> corners = findChessboard(viewOf(img), board);
    ASSERT_TRUE(corners.ok()) << corners.error().message;
    views.push_back({"view" + std::to_string(views.size()), *corners});
  }
  CalibrationSettings cs;
  cs.zeroTangentDist = true;
  Result<CalibrationResult> r = calibrateCamera(views, board, 640, 480, cs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->rms_px, 0.2);
  ASSERT_EQ(r->views.size(), views.size());
  for (const ViewResidual& v : r->views) EXPECT_LT(v.rms_px, 0.3) << v.name;
  EXPECT_NEAR(r->camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(r->camera.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(r->camera.cx, truth.cx, 2.0);
  EXPECT_NEAR(r->camera.cy, truth.cy, 2.0);
  EXPECT_NEAR(r->camera.distortion[0], truth.distortion[0], 0.02);
  EXPECT_NEAR(r->camera.distortion[1], truth.distortion[1], 0.05);
  // Independent check of the whole model: projection against the true camera across the field the boards covered
  // (normalised |x| <= 0.3, |y| <= 0.22; beyond it the polynomial extrapolates). Without distortion this is
  // < 0.5 px; with k1 = -0.22 the estimate carries a ~1 px bias at the field edge (cx, cy low by ~0.5 px, k2 high),
  // which 10 synthetic views did not remove — not yet explained (the distortion resampling is a suspect).
  double worst = 0;
  for (double x : {-0.3, 0.0, 0.3})
    for (double y : {-0.22, 0.0, 0.22}) {
      const Vec3 p(x, y, 1.0);
      worst = std::max(worst, (r->camera.project(p) - truth.project(p)).norm());
    }
  EXPECT_LT(worst, 1.5) << "fx " << r->camera.fx << " fy " << r->camera.fy << " cx " << r->camera.cx << " cy "
                        << r->camera.cy << " k " << r->camera.distortion[0] << " " << r->camera.distortion[1] << " "
                        << r->camera.distortion[2] << " " << r->camera.distortion[3];
  // Round trip through the YAML file the tool writes.
  Result<std::string> yaml = writeCalibrationYaml(r->camera, {r->rms_px, static_cast<int>(views.size()), "", "9x6"});
  ASSERT_TRUE(yaml.ok());
  Result<CameraIntrinsics> back = parseCalibrationYaml(*yaml, "calib.yaml");
  ASSERT_TRUE(back.ok());
  EXPECT_DOUBLE_EQ(back->fx, r->camera.fx);
}

TEST(Calibration, RejectsBadInput) {
  const ChessboardSpec board{9, 6, 0.03};
  cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(200));
  Result<std::vector<Vec2>> none = findChessboard(viewOf(blank), board);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("not found"), std::string::npos);
  EXPECT_FALSE(ChessboardSpec({7, 7, 0.03}).validate().ok());
  EXPECT_FALSE(ChessboardSpec({9, 6, 0.0}).validate().ok());
  std::vector<BoardView> two(2, BoardView{"a", std::vector<Vec2>(54, Vec2(1, 1))});
  EXPECT_FALSE(calibrateCamera(two, board, 640, 480).ok());
  std::vector<BoardView> wrong(3, BoardView{"b", std::vector<Vec2>(53, Vec2(1, 1))});
  Result<CalibrationResult> w = calibrateCamera(wrong, board, 640, 480);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("'b'"), std::string::npos);
}

TEST(Calibration, BoardFilesParse) {
  // The board folder's calibration files (another folder's data) must be readable by this parser.
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(FACELIGHT_SOURCE_DIR) / "board" / "calibration";
  if (!fs::exists(dir)) GTEST_SKIP() << "no board calibration files at " << dir;
  int n = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    Result<CameraIntrinsics> c = parseCalibrationYaml(ss.str(), e.path().string());
    EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
    ++n;
  }
  if (n == 0) GTEST_SKIP() << "no .yaml files in " << dir;
}

}  // namespace
}  // namespace facelight::tracking
