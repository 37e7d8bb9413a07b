// Detection time per frame (and the pose solve and filter step) at 640x480 and 1280x720, per decimation.
//   ./run bench  (or build-*/tests/tracking/bench_tracking)
#include <benchmark/benchmark.h>

#include "facelight/tracking/marker_tracker.hpp"
#include "facelight/tracking/synthetic.hpp"
#include "facelight/tracking/tag_detector.hpp"

namespace facelight::tracking {
namespace {

struct Fixture {
  CameraIntrinsics cam;
  cv::Mat image;
  Iso3 truth;
};

const Fixture& fixture(int width) {
  static Fixture f640, f1280;
  Fixture& f = width == 640 ? f640 : f1280;
  if (f.image.empty()) {
    f.cam = pinholeFromFov(width, width == 640 ? 480 : 720, degToRad(62));
    f.truth = lookAtTarget(1.5, degToRad(35), degToRad(20), Vec2(60, -40), &f.cam);
    const TagFamilyInfo fam = std::move(tagFamilyInfo("tag36h11")).value();
    f.image = addNoise(renderScene(f.cam, {std::move(tagTarget(fam, 3, 0.16, f.truth)).value()}), 3.0, 1);
  }
  return f;
}

AprilTagDetector& detector() {
  static AprilTagDetector d = std::move(AprilTagDetector::create({})).value();
  return d;
}

// Args: width, decimate x10, refine edges.
void BM_Detect(benchmark::State& state) {
  const Fixture& f = fixture(static_cast<int>(state.range(0)));
  TagDetectorSettings s;
  s.decimate = static_cast<float>(state.range(1)) / 10.0f;
  s.refineEdges = state.range(2) != 0;
  if (!detector().retune(s).ok()) state.SkipWithError("retune failed");
  std::size_t found = 0;
  for (auto _ : state) {
    Result<TagDetections> d = detector().detect(viewOf(f.image), Timestamp{});
    found += d.ok() ? d->tags.size() : 0;
    benchmark::DoNotOptimize(found);
  }
  state.counters["tags_per_frame"] = static_cast<double>(found) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Detect)
    ->ArgsProduct({{640, 1280}, {10, 20, 30, 40}, {1}})
    ->Args({640, 20, 0})
    ->Args({1280, 20, 0})
    ->Unit(benchmark::kMillisecond);

void BM_SolvePose(benchmark::State& state) {
  const Fixture& f = fixture(640);
  TagDetectorSettings s;
  s.decimate = 1.0f;
  if (!detector().retune(s).ok()) state.SkipWithError("retune failed");
  Result<TagDetections> d = detector().detect(viewOf(f.image), Timestamp{});
  if (!d || d->tags.empty()) return state.SkipWithError("no tag");
  const TagLayout layout = singleTagLayout(3, 0.16);
  for (auto _ : state) {
    Result<PoseEstimate> e = solveLayoutPose(*d, layout, f.cam, {});
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_SolvePose)->Unit(benchmark::kMicrosecond);

void BM_FilterUpdate(benchmark::State& state) {
  Result<PoseFilter> f = PoseFilter::create({});
  PoseEstimate m;
  m.T_cam_layout = lookAtTarget(1.5, 0.5, 0);
  m.covariance = Mat6::Identity() * 1e-4;
  std::int64_t t = 0;
  for (auto _ : state) {
    m.stamp = Timestamp{std::chrono::nanoseconds(t += 33'333'333)};
    Result<FilteredPose> p = f->update(m);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_FilterUpdate)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace facelight::tracking

BENCHMARK_MAIN();
