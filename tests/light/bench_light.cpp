// Benchmarks of light estimation (issue 2's speed targets: estimation ≤ 1 ms per face; the whole front path
// detect + landmarks + estimate ≤ 10 ms per 640x480 frame, amortised). One core: run with taskset -c 0.
//   ./run bench BM_       or   build/tests/light/bench_light
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "facelight/datasets/pgm.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/thesis_estimator.hpp"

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
void BM_ShadingStride(benchmark::State& state) {
  light::ShadingSettings s;
  s.stride = static_cast<int>(state.range(0));
  s.coarseStride = std::max(s.stride, 6);
  shading(state, s);
}
void BM_Thesis(benchmark::State& state) {
  if (!face()) return state.SkipWithError("../shared absent");
  light::ThesisEstimator est(model(), {});
  for (auto _ : state) benchmark::DoNotOptimize(est.estimate(face()->view(), light::alignedCropObservation()));
}

// The front path on a 640x480 frame: dlib HOG detection + 68 landmarks + PnP + estimation. With N > 1 the detector
// runs every N frames and the landmarks are re-fitted in the previous box in between (tracking).
void BM_FrontPath(benchmark::State& state) {
  if (!face()) return state.SkipWithError("../shared absent");
  static auto lm = face::DlibLandmarkModel::load();
  if (!lm) return state.SkipWithError(lm.error().message.c_str());
  face::DlibOptions opt;
  opt.model.points.clear();
  for (const auto& p : model().landmarks)
    opt.model.points.emplace_back((p.x() + 0.5) / model().scale - 0.5, (p.y() + 0.5) / model().scale - 0.5,
                                  p.z() / model().scale);
  auto det = face::DlibFaceDetector::create(*lm, opt);
  if (!det) return state.SkipWithError(det.error().message.c_str());
  const cv::Mat crop(face()->height, face()->width, CV_8U, const_cast<std::uint8_t*>(face()->pixels.data()));
  auto padded = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
  const ImageView frame{padded->data, padded->cols, padded->rows, padded->step[0], PixelFormat::Gray8};
  light::ShadingEstimator est(model(), {});
  const int every = static_cast<int>(state.range(0));
  int n = 0;
  std::optional<FaceObservation> last;
  for (auto _ : state) {
    if (!last || n % every == 0) {
      auto faces = (*det)->detect(frame);
      if (faces && !faces->empty()) last = faces->front();
    } else {
      auto obs = (*det)->fitLandmarks(frame, last->box);
      if (obs) last = *obs;
    }
    ++n;
    if (last) benchmark::DoNotOptimize(est.estimate(frame, *last));
  }
}

}  // namespace

BENCHMARK(BM_ShadingDefault)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingMeanFaceOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingNoCastShadows)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShadingStride)->Arg(2)->Arg(4)->Arg(6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Thesis)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FrontPath)->Arg(1)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
