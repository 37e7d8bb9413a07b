#include "facelight/tracking/calibration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calibration_scene.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace facelight::tracking {
namespace {

using testing::calibrationBoardPoses;
using testing::calibrationTruth;
using testing::fieldProjectionError;

struct Session {
  std::vector<BoardView> views;
  std::vector<std::vector<Vec2>> truth;  ///< the exact projections, in the detected order
};

Session renderSession(const CameraIntrinsics& cam, const ChessboardSpec& board, int supersample) {
  Session s;
  RenderSettings rs;
  rs.supersample = supersample;
  const std::vector<Vec3> pts = chessboardCornerPoints(board.cols, board.rows, board.square_m);
  for (const Iso3& pose : calibrationBoardPoses(cam)) {
    const cv::Mat img = renderScene(cam, {chessboardTarget(board.cols, board.rows, board.square_m, pose)}, rs);
    Result<std::vector<Vec2>> corners = findChessboard(viewOf(img), board);
    EXPECT_TRUE(corners.ok()) << corners.error().message;
    if (!corners.ok()) continue;
    std::vector<Vec2> t;
    for (const Vec3& p : pts) t.push_back(cam.project(pose * p));
    // cv::findChessboardCorners may report the board from its other end.
    if (((*corners)[0] - t[0]).norm() > ((*corners)[0] - t.back()).norm()) std::reverse(t.begin(), t.end());
    s.views.push_back({"view" + std::to_string(s.views.size()), *corners});
    s.truth.push_back(std::move(t));
  }
  return s;
}

// The renderer is the oracle of every calibration test, so it is checked against the lens model first: corners
// found in a strongly distorted render sit where the true camera projects them. A wrong pixel-centre convention
// shows as a mean offset (0.5 px), a wrong inverse mapping as a radial error growing with radius.
TEST(SyntheticRenderer, DistortedChessboardCornersMatchTheLensModel) {
  const CameraIntrinsics truth = calibrationTruth();
  const ChessboardSpec board{9, 6, 0.03};
  const Session s = renderSession(truth, board, 4);
  ASSERT_EQ(s.views.size(), 10u);
  Vec2 mean = Vec2::Zero();
  double ss = 0;
  std::array<double, 5> radial{}, count{};
  int n = 0;
  for (std::size_t v = 0; v < s.views.size(); ++v)
    for (std::size_t i = 0; i < s.truth[v].size(); ++i) {
      const Vec2 d = s.views[v].corners[i] - s.truth[v][i];
      mean += d;
      ss += d.squaredNorm();
      ++n;
      const Vec2 r = s.truth[v][i] - Vec2(truth.cx, truth.cy);
      const std::size_t bin = std::min<std::size_t>(4, static_cast<std::size_t>(r.norm() / 75));
      radial[bin] += d.dot(r.normalized());
      count[bin] += 1;
    }
  mean /= n;
  EXPECT_LT(std::abs(mean.x()), 0.02) << "mean corner offset " << mean.transpose();
  EXPECT_LT(std::abs(mean.y()), 0.02) << "mean corner offset " << mean.transpose();
  EXPECT_LT(std::sqrt(ss / n), 0.09) << "corner rms against the lens model";
  for (std::size_t b = 0; b < radial.size(); ++b)
    if (count[b] >= 20) {
      EXPECT_LT(std::abs(radial[b] / count[b]), 0.04) << "radial error at r ~ " << 75 * b << " px";
    }
}

// Intrinsics from ten synthetic views, with and without strong distortion. Supersampling matters: at 2x2 samples
// per pixel the corners scatter by 0.10 px rms (worst 0.34) around the lens model and the fit lands up to ~1 px off
// at the field edge (k1 = -0.22: 1.06 px; no distortion: 0.50 px); at 8x8 the rms is 0.05-0.07 px and the field
// error 0.37-0.43 px. Exact corners recover the camera exactly; exact corners plus 0.06 px white noise give
// 0.45-0.79 px with k1 = -0.22 and 0.15-0.62 px without (six seeds): the edge error is the variance of this view
// set, about doubled by strong barrel distortion, not a bias of the renderer (see the test above).
void expectRecovers(const CameraIntrinsics& truth, double maxFieldError_px) {
  const ChessboardSpec board{9, 6, 0.03};
  const Session s = renderSession(truth, board, 8);
  ASSERT_EQ(s.views.size(), 10u);
  CalibrationSettings cs;
  cs.zeroTangentDist = true;
  Result<CalibrationResult> r = calibrateCamera(s.views, board, 640, 480, cs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->rms_px, 0.1);
  ASSERT_EQ(r->views.size(), s.views.size());
  for (const ViewResidual& v : r->views) EXPECT_LT(v.rms_px, 0.15) << v.name;
  EXPECT_NEAR(r->camera.fx, truth.fx, 0.002 * truth.fx);
  EXPECT_NEAR(r->camera.fy, truth.fy, 0.002 * truth.fy);
  EXPECT_NEAR(r->camera.cx, truth.cx, 1.0);
  EXPECT_NEAR(r->camera.cy, truth.cy, 1.0);
  EXPECT_NEAR(r->camera.distortion[0], truth.distortion[0], 0.01);
  EXPECT_NEAR(r->camera.distortion[1], truth.distortion[1], 0.03);
  EXPECT_LT(fieldProjectionError(r->camera, truth), maxFieldError_px)
      << "fx " << r->camera.fx << " fy " << r->camera.fy << " cx " << r->camera.cx << " cy " << r->camera.cy << " k "
      << r->camera.distortion[0] << " " << r->camera.distortion[1];
  // Round trip through the YAML file the tool writes.
  Result<std::string> yaml = writeCalibrationYaml(r->camera, {r->rms_px, static_cast<int>(s.views.size()), "", "9x6"});
  ASSERT_TRUE(yaml.ok());
  Result<CameraIntrinsics> back = parseCalibrationYaml(*yaml, "calib.yaml");
  ASSERT_TRUE(back.ok());
  EXPECT_DOUBLE_EQ(back->fx, r->camera.fx);
}

TEST(Calibration, RecoversIntrinsicsFromDistortedSyntheticChessboards) { expectRecovers(calibrationTruth(true), 0.6); }
TEST(Calibration, RecoversIntrinsicsFromUndistortedSyntheticChessboards) {
  expectRecovers(calibrationTruth(false), 0.6);
}

TEST(Calibration, ExactCornersRecoverTheCameraExactly) {
  const CameraIntrinsics truth = calibrationTruth();
  const ChessboardSpec board{9, 6, 0.03};
  std::vector<BoardView> views;
  for (const Iso3& pose : calibrationBoardPoses(truth)) {
    BoardView v{"exact", {}};
    for (const Vec3& p : chessboardCornerPoints(board.cols, board.rows, board.square_m))
      v.corners.push_back(truth.project(pose * p));
    views.push_back(std::move(v));
  }
  CalibrationSettings cs;
  cs.zeroTangentDist = true;
  Result<CalibrationResult> r = calibrateCamera(views, board, 640, 480, cs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->rms_px, 1e-3);  // corners go to OpenCV as float: ~1e-5 px rounding
  EXPECT_LT(fieldProjectionError(r->camera, truth), 0.01);
}

TEST(ViewSelection, MeanCornerDistanceIsOrderTolerant) {
  const std::vector<Vec2> a{{0, 0}, {10, 0}, {20, 0}};
  std::vector<Vec2> b = a;
  for (Vec2& p : b) p += Vec2(3, 4);
  EXPECT_DOUBLE_EQ(meanCornerDistance(a, b), 5.0);
  std::vector<Vec2> reversed(a.rbegin(), a.rend());
  EXPECT_DOUBLE_EQ(meanCornerDistance(a, reversed), 0.0);
  EXPECT_TRUE(std::isinf(meanCornerDistance(a, {{0, 0}})));
  EXPECT_TRUE(std::isinf(meanCornerDistance({}, {})));
}

TEST(ViewSelection, SkipsNearDuplicatesAndStopsWhenFull) {
  ViewSelector sel(2.0, 3);
  const std::vector<Vec2> base{{100, 100}, {120, 100}, {140, 100}, {100, 120}};
  auto shifted = [&](double dx) {
    std::vector<Vec2> v = base;
    for (Vec2& p : v) p.x() += dx;
    return v;
  };
  EXPECT_TRUE(std::isinf(sel.nearestDistance(base)));
  EXPECT_TRUE(sel.offer({"a", base}));
  EXPECT_FALSE(sel.offer({"a again", shifted(1.5)}));  // 1.5 px: the same view
  EXPECT_DOUBLE_EQ(sel.nearestDistance(shifted(1.5)), 1.5);
  EXPECT_TRUE(sel.offer({"b", shifted(2.5)}));
  EXPECT_FALSE(sel.offer({"c", shifted(3.0)}));  // 0.5 px from b
  EXPECT_TRUE(sel.offer({"d", shifted(30)}));
  EXPECT_TRUE(sel.full());
  EXPECT_FALSE(sel.offer({"e", shifted(90)}));
  ASSERT_EQ(sel.views().size(), 3u);
  EXPECT_EQ(sel.views()[1].name, "b");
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
