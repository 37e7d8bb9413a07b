// The ground renderer's cost per 640x360 frame of the default site (the field session renders 900 of them), by
// supersampling, and the 8-bit encoding with noise.
#include <benchmark/benchmark.h>

#include "facelight/synth/ground_render.hpp"

namespace facelight::synth {
namespace {

Iso3 siteView() {
  // A hand-held unit 1.3 m up, 0.9 m before the tag, looking down 45° towards +y (the trench beyond the tag).
  const Vec3 c(0.1, -0.9, 1.3), target(0, 0.4, 0);
  const Vec3 f = (target - c).normalized();
  const Vec3 right = f.cross(Vec3::UnitZ()).normalized();
  Iso3 T = Iso3::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = f.cross(right);
  T.linear().col(2) = f;
  T.translation() = c;
  return T;
}

void BM_RenderGround(benchmark::State& state) {
  const GroundScene scene = *defaultSiteScene(1);
  const GroundLighting light = *skyLighting(Vec3(0.4, -0.5, 0.6).normalized(), 3.0, 0.0);
  const tracking::CameraIntrinsics cam = tracking::pinholeFromFov(640, 360, degToRad(62));
  GroundRenderSettings rs;
  rs.supersample = static_cast<int>(state.range(0));
  cv::Mat out(cam.height, cam.width, CV_32FC3);
  for (auto _ : state) {
    if (!renderGroundRows(scene, light, cam, siteView(), rs, 0, cam.height, out).ok()) state.SkipWithError("render");
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_RenderGround)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_EncodeFrame(benchmark::State& state) {
  const GroundScene scene = *defaultSiteScene(1);
  const GroundLighting light = *skyLighting(Vec3(0.4, -0.5, 0.6).normalized(), 3.0, 0.0);
  const tracking::CameraIntrinsics cam = tracking::pinholeFromFov(640, 360, degToRad(62));
  const cv::Mat rad = *renderGround(scene, light, cam, siteView(), {});
  SensorSettings s;
  s.gain = 0.02;
  s.readNoise = 2.0 / 255;
  s.fullWell_e = 5000;
  for (auto _ : state) benchmark::DoNotOptimize(encodeFrame(rad, s));
}
BENCHMARK(BM_EncodeFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facelight::synth

BENCHMARK_MAIN();
