// Face path timings per 640x480 frame: Haar and dlib detection, landmarks in a known box, head pose, similarity fit,
// and the amortised front path (detect every N frames, track between). Frames: a yaleb-dev crop centred in 640x480.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facelight/datasets/pgm.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/face/tracker.hpp"

namespace facelight::face {
namespace {

const std::filesystem::path kCrop =
    std::filesystem::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev/yaleB01/yaleB01_P00A+000E+00.pgm";

const cv::Mat* frame() {
  static const cv::Mat f = [] {
    auto img = datasets::readPgm(kCrop);
    if (!img) return cv::Mat();
    const cv::Mat crop(img->height, img->width, CV_8U, img->pixels.data());
    auto p = padIntoFrame(crop, 640, 480, PadMode::MidGray);
    return p ? *p : cv::Mat();
  }();
  return f.empty() ? nullptr : &f;
}

ImageView view(const cv::Mat& m) { return ImageView{m.data, m.cols, m.rows, m.step[0], PixelFormat::Gray8}; }

std::shared_ptr<const DlibLandmarkModel> model() {
  static const auto m = DlibLandmarkModel::load();
  return m ? *m : nullptr;
}

void BM_HaarDetect(benchmark::State& state) {
  auto det = HaarFaceDetector::create();
  if (!frame() || !det) return state.SkipWithError("yaleb-dev or opencv-data absent");
  for (auto _ : state) benchmark::DoNotOptimize((*det)->detect(view(*frame())));
}
BENCHMARK(BM_HaarDetect)->Unit(benchmark::kMillisecond);

void BM_DlibDetect(benchmark::State& state, PreprocessOptions pre) {
  if (!frame() || !model()) return state.SkipWithError("yaleb-dev or libdlib-data absent");
  DlibOptions o;
  o.preprocess = pre;
  auto det = DlibFaceDetector::create(model(), o);
  for (auto _ : state) benchmark::DoNotOptimize((*det)->detect(view(*frame())));
}
BENCHMARK_CAPTURE(BM_DlibDetect, none, PreprocessOptions{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DlibDetect, clahe2, PreprocessOptions{1.0, false, 2.0, 1.0})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DlibDetect, x0 .5, PreprocessOptions{1.0, false, 0.0, 0.5})->Unit(benchmark::kMillisecond);

void BM_Landmarks(benchmark::State& state) {
  if (!frame() || !model()) return state.SkipWithError("yaleb-dev or libdlib-data absent");
  auto det = DlibFaceDetector::create(model(), {});
  auto faces = (*det)->detect(view(*frame()));
  if (!faces || faces->empty()) return state.SkipWithError("no face found");
  const Rect box = faces->front().box;
  for (auto _ : state) benchmark::DoNotOptimize((*det)->fitLandmarks(view(*frame()), box));
}
BENCHMARK(BM_Landmarks)->Unit(benchmark::kMicrosecond);

void BM_HeadPose(benchmark::State& state) {
  const LandmarkTemplate& t = genericLandmarkTemplate();
  const PinholeIntrinsics cam = PinholeIntrinsics::fromHorizontalFov(640, 480, degToRad(60));
  const Quat r = rotationFromYawPitchRoll(0.3, -0.2, 0.1);
  std::vector<Vec2> pts;
  for (const Vec3& p : t.points) {
    const Vec3 c = r * (p - Vec3(82, 110, 0)) + Vec3(0, 0, 800);
    pts.emplace_back(cam.fx * c.x() / c.z() + cam.cx, cam.fy * c.y() / c.z() + cam.cy);
  }
  for (auto _ : state) benchmark::DoNotOptimize(solveHeadPose(pts, t, cam));
}
BENCHMARK(BM_HeadPose)->Unit(benchmark::kMicrosecond);

/// The weak-perspective pose the eval's default uses, with 0.5 px noise (so Gauss–Newton has work to do).
void BM_WeakPerspectivePose(benchmark::State& state) {
  const LandmarkTemplate& t = genericLandmarkTemplate();
  const Quat r = rotationFromYawPitchRoll(0.3, -0.2, 0.1);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<Vec2> pts;
  for (const Vec3& p : t.points) pts.push_back(1.1 * (r * p).head<2>() + Vec2(300 + noise(rng), 200 + noise(rng)));
  const std::vector<double> w = SimilarityFit{0.0, 0.5, 1.0, 2.0, 0.0, 0.0}.weights68();
  for (auto _ : state) benchmark::DoNotOptimize(solveWeakPerspectivePose(pts, t, w));
}
BENCHMARK(BM_WeakPerspectivePose)->Unit(benchmark::kMicrosecond);

void BM_SimilarityFit(benchmark::State& state) {
  const std::vector<Vec2> m = templateXY(genericLandmarkTemplate());
  std::vector<Vec2> img;
  for (const Vec2& p : m) img.push_back(Similarity2{1.3, 0.2, Vec2(200, 100)}.apply(p));
  for (auto _ : state) benchmark::DoNotOptimize(fitSimilarity(m, img));
}
BENCHMARK(BM_SimilarityFit)->Unit(benchmark::kMicrosecond);

/// The amortised front path: a 30-frame sequence of the face moving 3 px per frame, detect every N, track between.
void BM_FrontPath(benchmark::State& state) {
  if (!frame() || !model()) return state.SkipWithError("yaleb-dev or libdlib-data absent");
  const int n = static_cast<int>(state.range(0));
  const auto method = state.range(1) == 0 ? TrackMethod::LandmarkRefit : TrackMethod::OpticalFlow;
  std::vector<cv::Mat> seq;
  for (int k = 0; k < 30; ++k) {
    cv::Mat moved;
    cv::warpAffine(*frame(), moved, cv::Matx23d(1, 0, 3.0 * k - 45, 0, 1, 0), frame()->size(), cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    seq.push_back(moved);
  }
  auto det = DlibFaceDetector::create(model(), {});
  auto tracker = FaceTracker::create(**det, TrackerOptions{n, method, 8.0});
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker->update(view(seq[k % seq.size()])));
    ++k;
  }
  state.SetLabel(method == TrackMethod::LandmarkRefit ? "refit" : "flow");
}
BENCHMARK(BM_FrontPath)
    ->ArgsProduct({{1, 5, 10, 30}, {0, 1}})
    ->ArgNames({"N", "flow"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace facelight::face

BENCHMARK_MAIN();
