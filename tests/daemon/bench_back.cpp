// The daemon's back path on one core: marker, light, draw and present (EGL surfaceless on Mesa's llvmpipe, so the
// draw is CPU work here; on the unit's GPU it is not). The front path's costs are bench_daemon's.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "facelight/daemon/back_path.hpp"
#include "facelight/daemon/marker_light.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace facelight::daemon {
namespace {

// One back-path step on 640x480 (a 0.3 m tag at 4 m, the column drum on it, EGL surfaceless on llvmpipe without
// read-back): AprilTag detection, the smoothed pose, the sky re-projected only when the light moves, the draw and
// the present. arg: 1 = under a sun that turns 1° every frame (the sky and the tone mapping redone each frame),
// 0 = a still sun.
void BM_BackPathStep(benchmark::State& state) {
  const tracking::CameraIntrinsics cam = tracking::pinholeFromFov(640, 480, degToRad(60));
  const Iso3 T_cam_tag = tracking::lookAtTarget(4.0, degToRad(-55));
  auto family = tracking::tagFamilyInfo("tag36h11");
  auto tag = family ? tracking::tagTarget(*family, 0, 0.3, T_cam_tag) : Result<tracking::PlanarTarget>(family.error());
  if (!tag) return state.SkipWithError(tag.error().message.c_str());
  const cv::Mat frame = tracking::renderScene(cam, {*tag});
  output::SurfacelessOptions oo;
  oo.width = 640;
  oo.height = 480;
  oo.readBack = false;
  auto out = output::SurfacelessOutput::create(oo);
  if (!out) return state.SkipWithError(out.error().message.c_str());
  BackPathSettings bs;
  bs.camera = cam;
  bs.layout = tracking::singleTagLayout(0, 0.3);
  bs.bakeSamples = 64;
  auto path = BackPath::create(bs, std::move(*out));
  if (!path) return state.SkipWithError(path.error().message.c_str());
  LightEstimate front;
  front.valid = true;
  front.lights.push_back(DirectionalLight{});
  front.lights[0].confidence = 0.9;
  std::uint32_t seq = 0;
  std::size_t markers = 0;
  for (auto _ : state) {
    const double az = state.range(0) ? degToRad(static_cast<double>(seq)) : 0.0;
    front.lights[0].direction = T_cam_tag.linear() * Vec3(0.5 * std::cos(az), 0.5 * std::sin(az), 0.87).normalized();
    const BackResult r =
        (*path)->process(BackFrame{tracking::viewOf(frame), Timestamp{std::chrono::milliseconds(33 * seq)}, seq, {}, {}},
                         &front, std::nullopt);
    ++seq;
    markers += r.markerFound ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["marker"] = benchmark::Counter(static_cast<double>(markers) / static_cast<double>(seq));
}
BENCHMARK(BM_BackPathStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The marker as a reflectance reference, per frame (issue 28): its 100 printed cells sampled in a 640x360 BGR frame
// at the pose (sampleMarkerCells) and the ground's illuminance from them (photometry::markerIlluminance), the tag
// 0.16 m at arg/10 m (the field session's back camera is ~2.3 m away: cells of ~3–5 px, 1 px sampled each; at 1 m
// ~10 px, 3x3 each).
void BM_MarkerLight(benchmark::State& state) {
  tracking::CameraIntrinsics cam;
  cam.width = 640;
  cam.height = 360;
  cam.fx = cam.fy = 520;
  cam.cx = 319.5;
  cam.cy = 179.5;
  const Iso3 T_cam_tag = tracking::lookAtTarget(static_cast<double>(state.range(0)) / 10, degToRad(-40));
  auto family = tracking::tagFamilyInfo("tag36h11");
  auto tag = family ? tracking::tagTarget(*family, 0, 0.16, T_cam_tag) : Result<tracking::PlanarTarget>(family.error());
  if (!tag) return state.SkipWithError(tag.error().message.c_str());
  tag->texture.convertTo(tag->texture, CV_8U, 180.0 / 255, 40);
  cv::Mat gray = tracking::renderScene(cam, {*tag}), bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  const ImageView view{bgr.data, bgr.cols, bgr.rows, bgr.step[0], PixelFormat::Bgr8};
  auto cells = markerCellTemplate(tracking::singleTagLayout(0, 0.16));
  if (!cells) return state.SkipWithError(cells.error().message.c_str());
  photometry::PixelEncoding enc;
  enc.response = *photometry::CameraResponse::gamma(2.2);
  photometry::Exposure e;
  e.exposure_s = 1.5e-4;
  e.fNumber = 2.2;
  std::size_t sampled = 0;
  for (auto _ : state) {
    const auto samples = sampleMarkerCells(view, cam, T_cam_tag, *cells);
    auto m = photometry::markerIlluminance(samples, enc, e, photometry::SensorCalibration{1.0}, {});
    benchmark::DoNotOptimize(m);
    sampled = samples.size();
  }
  state.counters["cells"] = static_cast<double>(sampled);
}
BENCHMARK(BM_MarkerLight)->Arg(10)->Arg(23)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace facelight::daemon
BENCHMARK_MAIN();
