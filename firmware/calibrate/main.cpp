// facelight-calibrate: calibrate a camera from chessboard images.
//
//   facelight-calibrate --images DIR --cols 9 --rows 6 --square 0.025 --out back.yaml
//   facelight-calibrate --make-synthetic DIR     (views of a known camera, to try the tool; truth in DIR/truth.yaml)
//
// Live camera / recording input is not wired yet: capture stills with facelight-record + facelight-export (PNG)
// and point --images at them.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "facelight/tracking/calibration.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace fs = std::filesystem;
using namespace facelight;
using namespace facelight::tracking;

namespace {

int writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) {
    std::fprintf(stderr, "facelight-calibrate: cannot write %s\n", path.c_str());
    return 1;
  }
  return 0;
}

int makeSynthetic(const fs::path& dir, const ChessboardSpec& board) {
  fs::create_directories(dir);
  CameraIntrinsics cam;
  cam.width = 1280;
  cam.height = 720;
  cam.fx = cam.fy = 1000;
  cam.cx = 642;
  cam.cy = 358;
  cam.distortion = {-0.18, 0.05, 0, 0, 0};
  const double tilts[][2] = {{0, 0}, {25, 5}, {-25, -5}, {15, 30}, {-15, -30}, {30, 15}, {-30, 10}, {10, -20}};
  const double offsets[][2] = {{0, 0},     {-200, -120}, {200, -120}, {-200, 120},
                               {200, 120}, {0, -130},    {0, 130},    {90, 0}};
  for (int i = 0; i < 8; ++i) {
    const Iso3 pose =
        lookAtTarget(0.75, degToRad(tilts[i][0]), degToRad(tilts[i][1]), Vec2(offsets[i][0], offsets[i][1]), &cam);
    const cv::Mat img = renderScene(cam, {chessboardTarget(board.cols, board.rows, board.square_m, pose)});
    const fs::path p = dir / ("view_" + std::to_string(i) + ".png");
    if (!cv::imwrite(p.string(), img)) {
      std::fprintf(stderr, "facelight-calibrate: cannot write %s\n", p.c_str());
      return 1;
    }
  }
  Result<std::string> yaml = writeCalibrationYaml(cam, {-1, 0, "synthetic truth", ""});
  if (!yaml) return std::fprintf(stderr, "facelight-calibrate: %s\n", yaml.error().message.c_str()), 1;
  std::printf("wrote 8 synthetic %dx%d views and truth.yaml to %s\n", cam.width, cam.height, dir.c_str());
  return writeText(dir / "truth.yaml", *yaml);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-calibrate: camera intrinsics and distortion from chessboard images"};
  std::string imagesDir, outPath, synthDir;
  ChessboardSpec board;
  CalibrationSettings settings;
  app.add_option("--images", imagesDir, "folder of chessboard images (png, jpg, pgm, bmp)");
  app.add_option("--cols", board.cols, "inner corners along a row")->capture_default_str();
  app.add_option("--rows", board.rows, "inner corners along a column")->capture_default_str();
  app.add_option("--square", board.square_m, "square edge, metres")->capture_default_str();
  app.add_option("--out", outPath, "OpenCV calibration YAML to write");
  app.add_flag("--zero-tangent", settings.zeroTangentDist, "fix p1 = p2 = 0");
  app.add_flag("--fix-aspect", settings.fixAspectRatio, "fix fx/fy");
  app.add_flag("!--free-k3", settings.fixK3, "estimate k3 too (wide lenses)");
  app.add_option("--make-synthetic", synthDir, "write synthetic views of a known camera to this folder and exit");
  CLI11_PARSE(app, argc, argv);

  if (Status s = board.validate(); !s)
    return std::fprintf(stderr, "facelight-calibrate: %s\n", s.error().message.c_str()), 2;
  if (!synthDir.empty()) return makeSynthetic(synthDir, board);
  if (imagesDir.empty()) return std::fprintf(stderr, "facelight-calibrate: --images DIR is required\n"), 2;

  std::vector<fs::path> files;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(imagesDir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".bmp") files.push_back(e.path());
  }
  if (ec) return std::fprintf(stderr, "facelight-calibrate: %s: %s\n", imagesDir.c_str(), ec.message().c_str()), 1;
  std::sort(files.begin(), files.end());

  std::vector<BoardView> views;
  int width = 0, height = 0;
  std::printf("%-40s %s\n", "image", "board");
  for (const fs::path& f : files) {
    const cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      std::printf("%-40s unreadable, skipped\n", f.filename().c_str());
      continue;
    }
    if (width == 0) width = img.cols, height = img.rows;
    if (img.cols != width || img.rows != height) {
      std::printf("%-40s %dx%d differs from %dx%d, skipped\n", f.filename().c_str(), img.cols, img.rows, width, height);
      continue;
    }
    Result<std::vector<Vec2>> corners = findChessboard(viewOf(img), board);
    if (!corners) {
      std::printf("%-40s not found, skipped\n", f.filename().c_str());
      continue;
    }
    std::printf("%-40s %zu corners\n", f.filename().c_str(), corners->size());
    views.push_back({f.filename().string(), std::move(corners).value()});
  }
  Result<CalibrationResult> r = calibrateCamera(views, board, width, height, settings);
  if (!r) return std::fprintf(stderr, "facelight-calibrate: %s\n", r.error().message.c_str()), 1;

  std::printf("\n%-40s %s\n", "view", "rms reprojection (px)");
  for (const ViewResidual& v : r->views) std::printf("%-40s %.4f\n", v.name.c_str(), v.rms_px);
  std::printf("\nRMS reprojection over %zu views: %.4f px\n", r->views.size(), r->rms_px);
  const CameraIntrinsics& c = r->camera;
  std::printf("fx %.3f fy %.3f cx %.3f cy %.3f  distortion", c.fx, c.fy, c.cx, c.cy);
  for (double d : c.distortion) std::printf(" %.6f", d);
  std::printf("\n");
  if (!outPath.empty()) {
    char when[32];
    const std::time_t now = std::time(nullptr);  // metadata of a file for people, not a sensor timestamp
    std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    CalibrationMetadata meta{r->rms_px, static_cast<int>(r->views.size()), when,
                             "chessboard " + std::to_string(board.cols) + "x" + std::to_string(board.rows) + ", " +
                                 std::to_string(board.square_m) + " m"};
    Result<std::string> yaml = writeCalibrationYaml(c, meta);
    if (!yaml) return std::fprintf(stderr, "facelight-calibrate: %s\n", yaml.error().message.c_str()), 1;
    if (writeText(outPath, *yaml) != 0) return 1;
    std::printf("wrote %s\n", outPath.c_str());
  }
  return 0;
}
