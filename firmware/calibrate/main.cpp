// facelight-calibrate: calibrate a camera from chessboard views.
//
//   facelight-calibrate --images DIR --cols 9 --rows 6 --square 0.025 --out back.yaml
//   facelight-calibrate --device /dev/video2 --cols 9 --rows 6 --square 0.025 --out back.yaml   (live V4L2)
//   facelight-calibrate --recording session.flrec --stream back --out back.yaml                  (replay)
//   facelight-calibrate --make-synthetic DIR     (views of a known camera, to try the tool; truth in DIR/truth.yaml)
//
// Frames from a device or a recording go through the same FrameSource interface (drivers/v4l2, drivers/recording);
// every --every'th frame is searched for the board, near-duplicate views (mean corner shift below --min-shift px
// to a view already taken) are skipped, and collection stops at --max-views (or the recording's end, or
// --duration seconds live). Progress goes to stdout, one line per accepted view.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string_view>

#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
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

struct CollectOptions {
  int every = 5;            ///< search every n-th frame for the board
  double minShift_px = 15;  ///< near-duplicate threshold (mean corner shift)
  std::size_t maxViews = 25;
  double duration_s = 120;  ///< live only: stop after this long
};

// One candidate view: find the board, skip near-duplicates, print a progress line.
void offerView(ViewSelector& sel, const std::string& name, const ImageView& image, const ChessboardSpec& board,
               int& seen, int& found) {
  ++seen;
  Result<std::vector<Vec2>> corners = findChessboard(image, board);
  if (!corners) return;
  ++found;
  const double nearest = sel.nearestDistance(*corners);
  if (sel.offer({name, std::move(corners).value()}))
    std::printf("view %2zu  %-28s accepted (nearest taken view %.1f px away)\n", sel.views().size(), name.c_str(),
                nearest);
}

// Decode a frame into a grey image we own (MJPEG) or borrow (raw formats).
Result<ImageView> frameImage(const drivers::Frame& f, cv::Mat& decoded) {
  if (drivers::isCompressed(f.format().fourcc)) {
    const drivers::FramePlane& p = f.planes().at(0);
    const cv::Mat bytes(1, static_cast<int>(p.bytesUsed), CV_8UC1, const_cast<std::uint8_t*>(p.data));
    decoded = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
    if (decoded.empty()) return makeError("frame " + std::to_string(f.sequence()) + ": MJPEG does not decode");
    return viewOf(decoded);
  }
  return f.image();
}

// Pull frames from a source (live or replay) until the selector is full, the stream ends or time runs out.
int collectFromSource(drivers::FrameSource& src, const ChessboardSpec& board, const CollectOptions& o,
                      ViewSelector& sel, int& width, int& height, bool live) {
  if (Status s = src.start(); !s) {
    std::fprintf(stderr, "facelight-calibrate: cannot start %s: %s\n", src.name().c_str(), s.error().message.c_str());
    return 1;
  }
  const drivers::FrameFormat& fmt = src.format();
  width = fmt.width;
  height = fmt.height;
  std::printf("source %s: %s; searching every %d. frame, near-duplicate below %.1f px, up to %zu views\n",
              src.name().c_str(), fmt.describe().c_str(), o.every, o.minShift_px, o.maxViews);
  const auto t0 = std::chrono::steady_clock::now();
  int frames = 0, seen = 0, found = 0;
  while (!sel.full()) {
    if (live && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o.duration_s) break;
    drivers::NextFrame n = src.next(std::chrono::milliseconds(2000));
    if (n.status == drivers::NextStatus::EndOfStream) break;
    if (n.status == drivers::NextStatus::Timeout) continue;
    if (n.status != drivers::NextStatus::Frame) {
      std::fprintf(stderr, "facelight-calibrate: %s: %s\n", src.name().c_str(),
                   n.message.empty() ? "device lost" : n.message.c_str());
      src.stop();
      return 1;
    }
    if (frames++ % o.every != 0) continue;
    cv::Mat decoded;
    Result<ImageView> img = frameImage(n.frame, decoded);
    if (!img) {
      std::printf("frame %u: %s, skipped\n", n.frame.sequence(), img.error().message.c_str());
      continue;
    }
    offerView(sel, "frame " + std::to_string(n.frame.sequence()), *img, board, seen, found);
    if (seen % 50 == 0)
      std::printf("... %d frames, %d searched, board in %d, %zu views kept\n", frames, seen, found, sel.views().size());
  }
  src.stop();
  std::printf("%d frames, %d searched, board in %d, %zu views kept (%d near-duplicates skipped)\n", frames, seen, found,
              sel.views().size(), found - static_cast<int>(sel.views().size()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-calibrate: camera intrinsics and distortion from chessboard views"};
  std::string imagesDir, device, recordingPath, stream, outPath, synthDir;
  ChessboardSpec board;
  CalibrationSettings settings;
  CollectOptions collect;
  int devWidth = 1280, devHeight = 720;
  std::string devFourcc = "YUYV";
  app.add_option("--images", imagesDir, "folder of chessboard images (png, jpg, pgm, bmp)");
  app.add_option("--device", device, "live V4L2 device, e.g. /dev/video2");
  app.add_option("--recording", recordingPath, "recording file to replay (facelight-record)");
  app.add_option("--stream", stream, "recording stream (default: the first)");
  app.add_option("--width", devWidth, "live: requested width")->capture_default_str();
  app.add_option("--height", devHeight, "live: requested height")->capture_default_str();
  app.add_option("--fourcc", devFourcc, "live: YUYV, MJPG, GREY or NV12")->capture_default_str();
  app.add_option("--every", collect.every, "search every n-th frame")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--min-shift", collect.minShift_px, "skip views whose corners moved less than this (mean px)")
      ->capture_default_str();
  app.add_option("--max-views", collect.maxViews, "stop after this many views")->capture_default_str();
  app.add_option("--duration", collect.duration_s, "live: stop after this many seconds")->capture_default_str();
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
  const int inputs = !imagesDir.empty() + !device.empty() + !recordingPath.empty();
  if (inputs != 1)
    return std::fprintf(stderr,
                        "facelight-calibrate: give exactly one of --images DIR, --device DEV, --recording FILE\n"),
           2;

  // --images keeps every view that shows the board (the photographer chose them); live and replayed streams are
  // thinned to distinct views.
  ViewSelector selector(imagesDir.empty() ? collect.minShift_px : 0.0,
                        imagesDir.empty() ? collect.maxViews : std::numeric_limits<std::size_t>::max());
  int width = 0, height = 0;
  if (!device.empty()) {
    drivers::v4l2::V4l2Config cfg;
    cfg.device = device;
    cfg.stream = "calibrate";
    cfg.width = devWidth;
    cfg.height = devHeight;
    if (devFourcc.size() != 4) return std::fprintf(stderr, "facelight-calibrate: --fourcc needs 4 characters\n"), 2;
    cfg.fourcc = drivers::makeFourcc(devFourcc[0], devFourcc[1], devFourcc[2], devFourcc[3]);
    if (Status s = drivers::v4l2::validate(cfg); !s)
      return std::fprintf(stderr, "facelight-calibrate: %s\n", s.error().message.c_str()), 2;
    drivers::v4l2::V4l2Capture cap(drivers::v4l2::linuxV4l2Io(), cfg);
    if (collectFromSource(cap, board, collect, selector, width, height, true) != 0) return 1;
  } else if (!recordingPath.empty()) {
    auto reader = drivers::recording::RecordingReader::open(recordingPath);
    if (!reader) return std::fprintf(stderr, "facelight-calibrate: %s\n", reader.error().message.c_str()), 1;
    drivers::recording::ReplayOptions ro;
    ro.stream = stream;
    auto replay = drivers::recording::ReplayFrameSource::create(*reader, ro);
    if (!replay) return std::fprintf(stderr, "facelight-calibrate: %s\n", replay.error().message.c_str()), 1;
    if (collectFromSource(**replay, board, collect, selector, width, height, false) != 0) return 1;
  } else {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(imagesDir, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".bmp") files.push_back(e.path());
    }
    if (ec) return std::fprintf(stderr, "facelight-calibrate: %s: %s\n", imagesDir.c_str(), ec.message().c_str()), 1;
    std::sort(files.begin(), files.end());
    int seen = 0, found = 0;
    for (const fs::path& f : files) {
      const cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
      if (img.empty()) {
        std::printf("%-40s unreadable, skipped\n", f.filename().c_str());
        continue;
      }
      if (width == 0) width = img.cols, height = img.rows;
      if (img.cols != width || img.rows != height) {
        std::printf("%-40s %dx%d differs from %dx%d, skipped\n", f.filename().c_str(), img.cols, img.rows, width,
                    height);
        continue;
      }
      const int before = found;
      offerView(selector, f.filename().string(), viewOf(img), board, seen, found);
      if (found == before) std::printf("%-40s board not found, skipped\n", f.filename().c_str());
    }
  }
  const std::vector<BoardView>& views = selector.views();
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
