// Benchmarks of light estimation (issue 2's speed targets: estimation ≤ 1 ms per face; the whole front path
// detect + track + estimate ≤ 10 ms per 640x480 frame, amortised). One core: run with taskset -c 0.
//   ./run bench BM_       or   build/tests/light/bench_light
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>

#include "facelight/datasets/pgm.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/face/tracker.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/shape_warp.hpp"
#include "facelight/light/thesis_estimator.hpp"
#include "facelight/light/user_face.hpp"

using namespace facelight;

namespace {

const light::FaceModel& model() {
  static const light::FaceModel m = [] {
    std::ifstream f(std::filesystem::path(FACELIGHT_SOURCE_DIR) / "assets" / "face_model.flfm", std::ios::binary);
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    auto r = light::parseFaceModel(bytes);
    if (!r) throw std::runtime_error(r.error().message);
    return std::move(*r);
  }();
  return m;
}

// A real face lit from the side (yaleB01, A+050E+00) when ../shared is there.
const datasets::GrayImage* face() {
  static const std::optional<datasets::GrayImage> img = []() -> std::optional<datasets::GrayImage> {
    auto r = datasets::readPgm(std::filesystem::path(FACELIGHT_SHARED_DIR) /
                               "data/yaleb-dev/yaleB01/yaleB01_P00A+050E+00.pgm");
    if (!r) return std::nullopt;
    return std::move(*r);
  }();
  return img ? &*img : nullptr;
}

void shading(benchmark::State& state, light::ShadingSettings s) {
  if (!face()) return state.SkipWithError("../shared absent");
  light::ShadingEstimator est(model(), s);
  for (auto _ : state) benchmark::DoNotOptimize(est.estimate(face()->view(), light::alignedCropObservation()));
}
void BM_ShadingDefault(benchmark::State& state) { shading(state, {}); }
// One subject's flash images (yaleB01's usable ones as the dataset scan lists them, in name order), one estimate per
// iteration in turn: the cost per face averaged over the lights, where BM_ShadingDefault times one side light (one of
// the dearer: it casts shadows).
void BM_ShadingOverASubjectsLights(benchmark::State& state) {
  static const std::vector<datasets::GrayImage> imgs = [] {
    std::vector<datasets::GrayImage> out;
    const auto ds = datasets::scanYaleDataset(std::filesystem::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev");
    if (!ds) return out;
    for (const auto& subject : ds->subjects)
      if (subject.name == "yaleB01")
        for (const auto& yi : subject.images)
          if (auto r = datasets::readPgm(yi.file)) out.push_back(std::move(*r));
    return out;
  }();
  if (imgs.empty()) return state.SkipWithError("../shared absent");
  light::ShadingEstimator est(model(), {});
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(est.estimate(imgs[i++ % imgs.size()].view(), light::alignedCropObservation()));
  state.counters["faces"] = static_cast<double>(imgs.size());
}
void BM_ShadingLambert(benchmark::State& state) {  // the plain Lambertian profile
  shading(state, light::lambertianRenderSettings());
}
void BM_ShadingMeanFaceOnly(benchmark::State& state) {
  light::ShadingSettings s;
  s.shapeModes = 0;
  shading(state, s);
}
void BM_ShadingNoCastShadows(benchmark::State& state) {
  light::ShadingSettings s;
  s.castShadows = false;
  shading(state, s);
}
void BM_ShadingHorizonBins(benchmark::State& state) {  // the cast-shadow map's azimuth bins (default 64)
  light::ShadingSettings s;
  s.horizonBins = static_cast<int>(state.range(0));
  shading(state, s);
}
void BM_ShadingStride(benchmark::State& state) {
  light::ShadingSettings s;
  s.stride = static_cast<int>(state.range(0));
  s.coarseStride = std::max(s.stride, 6);
  shading(state, s);
}
// The user's shape: the spline from the model's template onto the user's landmarks (here the template shifted and
// stretched a little), evaluated at every model pixel — once per user-shape update, not per frame.
std::vector<Vec2> userLandmarks() {
  std::vector<Vec2> u;
  const light::FaceModel& m = model();
  for (const Vec3& p : m.landmarks)
    u.emplace_back(light::fromScaledPixel(p.x(), m.scale) + 1.5, 1.03 * light::fromScaledPixel(p.y(), m.scale) - 2.0);
  return u;
}
void BM_MakeShapeWarp(benchmark::State& state) {
  const auto u = userLandmarks();
  for (auto _ : state) benchmark::DoNotOptimize(light::makeShapeWarp(model(), u, 1000));
}
// An estimate read through a user shape (the per-frame cost the warp adds: one shift per model pixel).
void BM_ShadingWithUserShape(benchmark::State& state) {
  if (!face()) return state.SkipWithError("../shared absent");
  light::ShadingEstimator est(model(), {});
  auto w = light::makeShapeWarp(model(), userLandmarks(), 1000);
  if (!w) return state.SkipWithError(w.error().message.c_str());
  est.setUserShape(std::move(*w));
  for (auto _ : state) benchmark::DoNotOptimize(est.estimate(face()->view(), light::alignedCropObservation()));
}
// One face step of the user face (light/user_face.hpp, solveUserFace with the depth integration) from N frames: the
// samples of yaleB01's frontal image paired with N lights in front of the face (the cost hardly depends on the
// values). A round of the alternation adds N estimates and, with the new depth, one horizon map (BM_HorizonMap).
void BM_SolveUserFace(benchmark::State& state) {
  if (!face()) return state.SkipWithError("../shared absent");
  auto samples = light::prepareFaceSamples(face()->view(), light::alignedCropObservation(), model(), {});
  if (!samples) return state.SkipWithError(samples.error().message.c_str());
  const auto n = static_cast<int>(state.range(0));
  const std::vector<Vec3> dirs = light::fibonacciSphere(4 * n);
  std::vector<light::UserFaceFrame> frames;
  for (const Vec3& d : dirs) {
    if (d.z() > -0.2 || static_cast<int>(frames.size()) == n) continue;  // lights in front of the face
    frames.push_back({*samples, d, 150.0, 20.0});
  }
  const light::HorizonMap hz = light::computeHorizonMap(model(), 64, 96);
  for (auto _ : state) benchmark::DoNotOptimize(light::solveUserFace(model(), {}, frames, &hz, {}));
}
// The horizon map (cast shadows) is built once per estimator: its cost by azimuth bins.
void BM_HorizonMap(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(light::computeHorizonMap(model(), static_cast<int>(state.range(0)), 96));
}

void BM_Thesis(benchmark::State& state) {
  if (!face()) return state.SkipWithError("../shared absent");
  light::ThesisEstimator est(model(), {});
  for (auto _ : state) benchmark::DoNotOptimize(est.estimate(face()->view(), light::alignedCropObservation()));
}

// The whole front path per 640x480 frame: a 30-frame sequence of a face (yaleB01, frontal light) moving 3 px per
// frame; dlib HOG detection every N frames, tracking between (landmark refit or optical flow; face/tracker.hpp), and
// the shading estimate on every frame. facelight-faceeval track gives what the tracking costs in error.
void BM_FrontPath(benchmark::State& state) {
  static const auto img = datasets::readPgm(std::filesystem::path(FACELIGHT_SHARED_DIR) /
                                            "data/yaleb-dev/yaleB01/yaleB01_P00A+000E+00.pgm");
  if (!img) return state.SkipWithError("../shared absent");
  static auto lm = face::DlibLandmarkModel::load();
  if (!lm) return state.SkipWithError(lm.error().message.c_str());
  auto det = face::DlibFaceDetector::create(*lm, {});
  if (!det) return state.SkipWithError(det.error().message.c_str());
  const cv::Mat crop(img->height, img->width, CV_8U, const_cast<std::uint8_t*>(img->pixels.data()));
  auto padded = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
  std::vector<cv::Mat> seq;
  for (int k = 0; k < 30; ++k) {
    cv::Mat moved;
    cv::warpAffine(*padded, moved, cv::Matx23d(1, 0, 3.0 * k - 45, 0, 1, 0), padded->size(), cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    seq.push_back(moved);
  }
  const auto method = state.range(1) == 0 ? face::TrackMethod::LandmarkRefit : face::TrackMethod::OpticalFlow;
  auto tracker = face::FaceTracker::create(**det, face::TrackerOptions{static_cast<int>(state.range(0)), method, 8.0});
  if (!tracker) return state.SkipWithError(tracker.error().message.c_str());
  light::ShadingEstimator est(model(), {});
  std::size_t k = 0, estimates = 0;
  for (auto _ : state) {
    const cv::Mat& f = seq[k++ % seq.size()];
    const ImageView frame{f.data, f.cols, f.rows, f.step[0], PixelFormat::Gray8};
    auto obs = tracker->update(frame);
    if (obs && obs->has_value()) {
      benchmark::DoNotOptimize(est.estimate(frame, rollOnly(**obs)));
      ++estimates;
    }
  }
  state.counters["estimated_fraction"] =
      static_cast<double>(estimates) / static_cast<double>(std::max<std::size_t>(k, 1));
  state.SetLabel(method == face::TrackMethod::LandmarkRefit ? "refit" : "flow");
}

}  // namespace

BENCHMARK(BM_ShadingDefault)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingOverASubjectsLights)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingLambert)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingMeanFaceOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingNoCastShadows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingHorizonBins)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingStride)->Arg(2)->Arg(4)->Arg(6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeShapeWarp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingWithUserShape)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SolveUserFace)->Arg(10)->Arg(30)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonMap)->Arg(16)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Thesis)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontPath)
    ->ArgsProduct({{1, 10, 30}, {0, 1}})
    ->ArgNames({"N", "flow"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_MAIN();
