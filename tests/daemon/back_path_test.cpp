// The back path on EGL surfaceless (Mesa llvmpipe): a synthetic AprilTag on the ground seen by the back camera at a
// known pose, the face's light carried into the marker frame, the find drawn over the frame; a frame without the
// marker shown as the camera saw it; the overcast fallbacks.
#include "facelight/daemon/back_path.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "facelight/render/scene_presets.hpp"
#include "facelight/render/transfer.hpp"
#include "facelight/tracking/synthetic.hpp"

using namespace facelight;
using namespace facelight::daemon;

namespace {

constexpr double kTag = 0.3;

struct Scene {
  tracking::CameraIntrinsics camera = tracking::pinholeFromFov(640, 480, degToRad(60));
  Iso3 T_cam_tag = tracking::lookAtTarget(4.0, degToRad(-55));
  cv::Mat gray;
};

Scene tagScene() {
  Scene s;
  auto family = tracking::tagFamilyInfo("tag36h11");
  EXPECT_TRUE(family.ok());
  auto target = tracking::tagTarget(*family, 0, kTag, s.T_cam_tag);
  EXPECT_TRUE(target.ok());
  s.gray = tracking::renderScene(s.camera, {*target});
  return s;
}

std::unique_ptr<BackPath> makePath(const Scene& s, const output::SurfacelessOutput** out) {
  output::SurfacelessOptions oo;
  oo.width = s.camera.width;
  oo.height = s.camera.height;
  auto o = output::SurfacelessOutput::create(oo);
  if (!o) return nullptr;  // the test skips: no EGL here
  *out = o->get();
  BackPathSettings bs;
  bs.camera = s.camera;
  bs.layout = tracking::singleTagLayout(0, kTag);
  bs.model = "column_drum";
  bs.bakeSamples = 64;
  auto p = BackPath::create(bs, std::move(*o));
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p ? std::move(*p) : nullptr;
}

LightEstimate sunIn(const Vec3& camera, double confidence = 0.9, bool overcast = false) {
  LightEstimate e;
  e.valid = true;
  e.overcast = overcast;
  DirectionalLight l;
  l.direction = camera.normalized();
  l.confidence = confidence;
  l.intensity = 1;
  e.lights.push_back(l);
  return e;
}

Timestamp at(int frame) { return Timestamp{std::chrono::milliseconds(33 * frame)}; }

// Pixels of the presented frame whose gray differs from the camera's by more than `levels`.
int changedPixels(const output::RgbaFrame& f, const cv::Mat& gray, int levels) {
  int n = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::uint8_t* p = &f.pixels[(static_cast<std::size_t>(y) * f.width + x) * 4];
      const int g = (p[0] + p[1] + p[2]) / 3;
      if (std::abs(g - gray.at<std::uint8_t>(y, x)) > levels) ++n;
    }
  return n;
}

}  // namespace

TEST(BackPath, TheFindStandsOnTheMarkerUnderTheFacesSun) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  // A sun high in the marker's sky, as the front camera sees it (identity mounts: front = back camera).
  const Vec3 sunMarker = Vec3(0.3, -0.4, 0.87).normalized();
  const LightEstimate front = sunIn(s.T_cam_tag.linear() * sunMarker);
  const BackResult r = path->process(tracking::viewOf(s.gray), at(1), 1, &front, std::nullopt);
  ASSERT_TRUE(r.markerFound) << r.note;
  EXPECT_TRUE(r.presented) << r.note;
  EXPECT_LT((r.marker->T_backcam_marker.translation() - s.T_cam_tag.translation()).norm(), 0.02);
  ASSERT_TRUE(r.sunLit) << r.note;
  EXPECT_LT(radToDeg(angleBetween(r.sunMarker, sunMarker)), 2.0);
  // The find covers part of the picture; the rest is the camera's (the shadow catcher leaves unshadowed ground).
  const output::RgbaFrame& f = out->lastFrame();
  ASSERT_EQ(f.width, 640);
  const int changed = changedPixels(f, s.gray, 6);
  std::printf("%d pixels drawn over (%.1f %%), %.1f ms\n", changed, 100.0 * changed / (640 * 480), r.ms);
  EXPECT_GT(changed, 640 * 480 / 100);
  EXPECT_LT(changed, 640 * 480 * 6 / 10);
}

TEST(BackPath, ACapturedFrameIsTheFrameAsPresented) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  const LightEstimate front = sunIn(s.T_cam_tag.linear() * Vec3(0.3, -0.4, 0.87).normalized());
  EXPECT_TRUE(path->process(tracking::viewOf(s.gray), at(1), 1, &front, std::nullopt).drawn.empty());  // not asked
  path->captureNext();
  const BackResult r = path->process(tracking::viewOf(s.gray), at(2), 2, &front, std::nullopt);
  ASSERT_TRUE(r.presented) << r.note;
  ASSERT_EQ(r.drawn.size(), cv::Size(640, 480));
  ASSERT_EQ(r.drawn.type(), CV_8UC3);
  // Read back before the present, it is what the output then read back itself: the same pixels, top row first.
  const output::RgbaFrame& f = out->lastFrame();
  int differ = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::uint8_t* p = &f.pixels[(static_cast<std::size_t>(y) * f.width + x) * 4];
      const cv::Vec3b q = r.drawn.at<cv::Vec3b>(y, x);
      if (q[0] != p[2] || q[1] != p[1] || q[2] != p[0]) ++differ;
    }
  EXPECT_EQ(differ, 0);
  EXPECT_TRUE(path->process(tracking::viewOf(s.gray), at(3), 3, &front, std::nullopt).drawn.empty());  // once
}

TEST(BackPath, TheEphemerisGivesTheSunsElevationAndTheFaceItsAzimuth) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  // The face reads the sun 8° too high; the fusion said it is the sun, at 35° elevation.
  const double az = degToRad(40);
  auto dir = [&](double elDeg) {
    const double el = degToRad(elDeg);
    return Vec3(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
  };
  const LightEstimate front = sunIn(s.T_cam_tag.linear() * dir(43));
  const BackResult r = path->process(tracking::viewOf(s.gray), at(1), 1, &front, degToRad(35));
  ASSERT_TRUE(r.sunLit) << r.note;
  EXPECT_TRUE(r.ephemeris);
  // Within the marker pose's error (the face's azimuth is kept, the elevation is exactly the ephemeris's).
  EXPECT_NEAR(radToDeg(std::asin(r.sunMarker.z())), 35.0, 1e-9);
  EXPECT_LT(radToDeg(angleBetween(r.sunMarker, dir(35))), 2.0);
  // Non-finite elevations are ignored (the face's own is drawn).
  const BackResult n = path->process(tracking::viewOf(s.gray), at(2), 2, &front, NAN);
  EXPECT_FALSE(n.ephemeris);
  EXPECT_LT(radToDeg(angleBetween(n.sunMarker, dir(43))), 2.0);
}

TEST(BackPath, WithoutTheMarkerTheCameraPictureIsShownAlone) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  const LightEstimate front = sunIn(Vec3(0, -1, 0.2));
  ASSERT_TRUE(path->process(tracking::viewOf(s.gray), at(1), 1, &front, std::nullopt).markerFound);
  // The marker leaves the view: the last pose is not drawn again.
  const cv::Mat empty(480, 640, CV_8UC1, cv::Scalar(128));
  const BackResult r = path->process(tracking::viewOf(empty), at(2), 2, &front, std::nullopt);
  EXPECT_FALSE(r.markerFound);
  EXPECT_TRUE(r.presented) << r.note;
  EXPECT_NE(r.note.find("marker"), std::string::npos) << r.note;
  EXPECT_EQ(changedPixels(out->lastFrame(), empty, 2), 0);
  EXPECT_EQ(out->framesPresented(), 2u);
}

TEST(BackPath, NoConfidentOrOnlyDiffuseLightIsDrawnUnderTheOvercastSky) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  const BackResult none = path->process(tracking::viewOf(s.gray), at(1), 1, nullptr, std::nullopt);
  ASSERT_TRUE(none.markerFound);
  EXPECT_FALSE(none.sunLit);
  EXPECT_NE(none.note.find("overcast"), std::string::npos) << none.note;
  EXPECT_TRUE(none.presented);
  const LightEstimate diffuse = sunIn(Vec3(0, -1, 0.2), 0.9, true), weak = sunIn(Vec3(0, -1, 0.2), 0.1);
  EXPECT_FALSE(path->process(tracking::viewOf(s.gray), at(2), 2, &diffuse, std::nullopt).sunLit);
  EXPECT_FALSE(path->process(tracking::viewOf(s.gray), at(3), 3, &weak, std::nullopt).sunLit);
  const LightEstimate sun = sunIn(s.T_cam_tag.linear() * Vec3(0, 0.5, 0.86));
  const BackResult lit = path->process(tracking::viewOf(s.gray), at(4), 4, &sun, std::nullopt);
  EXPECT_TRUE(lit.sunLit) << lit.note;
}

TEST(BackPath, RefusesWhatItCannotDrawWith) {
  BackPathSettings bs;  // no camera intrinsics
  output::SurfacelessOptions oo;
  auto o = output::SurfacelessOutput::create(oo);
  if (!o) GTEST_SKIP() << "no EGL surfaceless display here";
  auto p = BackPath::create(bs, std::move(*o));
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("camera"), std::string::npos) << p.error().message;
  EXPECT_FALSE(BackPath::create(bs, nullptr).ok());
  bs.camera = tracking::pinholeFromFov(640, 480, degToRad(60));
  bs.model = "no_such_model";
  auto o2 = output::SurfacelessOutput::create(oo);
  ASSERT_TRUE(o2.ok());
  auto q = BackPath::create(bs, std::move(*o2));
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.error().message.find("no_such_model"), std::string::npos) << q.error().message;
}

TEST(BackPath, SeveralFindsEachStandAtTheirPlacementInTheMarkersFrame) {
  // column_drum at the marker's origin and an arch from a find.toml 1 m along the marker's x: both are drawn (more of
  // the picture changes than with the drum alone, and where the arch stands); a find.toml whose asset is missing
  // is refused, naming it.
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto single = makePath(s, &out);
  if (!single) GTEST_SKIP() << "no EGL surfaceless display here";
  const LightEstimate front = sunIn(s.T_cam_tag.linear() * Vec3(0.3, -0.4, 0.87).normalized());
  ASSERT_TRUE(single->process(tracking::viewOf(s.gray), at(1), 1, &front, std::nullopt).presented);
  const output::RgbaFrame alone = out->lastFrame();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("fl-back-finds-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto arch = gl::siteModel("arch");
  ASSERT_TRUE(arch.ok());
  prt::BakeSettings b;
  b.samples = 16;
  auto t = prt::bakeTransfer(*arch, b);
  ASSERT_TRUE(t.ok());
  ASSERT_TRUE(prt::writeAsset(prt::PrtAsset{*arch, *t}, dir / "arch.flprt").ok());
  {
    std::ofstream toml(dir / "find.toml");
    toml << "name = \"arch 1\"\nasset = \"arch.flprt\"\n[pose]\ntranslation_m = [1.0, 0, 0]\n"
            "rotation_rpy_deg = [0, 0, 90]\nscale = 0.5\n";
  }
  output::SurfacelessOptions oo;
  oo.width = s.camera.width;
  oo.height = s.camera.height;
  auto o = output::SurfacelessOutput::create(oo);
  ASSERT_TRUE(o.ok());
  const output::SurfacelessOutput* out2 = o->get();
  BackPathSettings bs;
  bs.camera = s.camera;
  bs.layout = tracking::singleTagLayout(0, kTag);
  bs.bakeSamples = 64;
  bs.finds = {"column_drum", (dir / "find.toml").string()};
  auto both = BackPath::create(bs, std::move(*o));
  ASSERT_TRUE(both.ok()) << both.error().message;
  const BackResult r = (*both)->process(tracking::viewOf(s.gray), at(1), 1, &front, std::nullopt);
  ASSERT_TRUE(r.presented) << r.note;
  const output::RgbaFrame& two = out2->lastFrame();
  const int changedAlone = changedPixels(alone, s.gray, 6), changedTwo = changedPixels(two, s.gray, 6);
  EXPECT_GT(changedTwo, changedAlone + 640 * 480 / 200) << changedAlone << " vs " << changedTwo;
  // Where the arch stands (x = 1 m on the marker's ground, 0.1 m up): the two pictures differ there.
  const Vec3 p = s.T_cam_tag * Vec3(1.0, 0, 0.1);
  const int u = static_cast<int>(s.camera.fx * p.x() / p.z() + s.camera.cx);
  const int v = static_cast<int>(s.camera.fy * p.y() / p.z() + s.camera.cy);
  ASSERT_TRUE(u >= 0 && u < 640 && v >= 0 && v < 480) << u << "," << v;
  int differ = 0;
  for (int y = std::max(0, v - 10); y < std::min(480, v + 10); ++y)
    for (int x = std::max(0, u - 10); x < std::min(640, u + 10); ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * 640 + x) * 4;
      differ += std::abs(int(alone.pixels[i]) - int(two.pixels[i])) > 6;
    }
  EXPECT_GT(differ, 40);
  {
    std::ofstream toml(dir / "bad.toml");
    toml << "asset = \"missing.flprt\"\n";
  }
  auto o3 = output::SurfacelessOutput::create(oo);
  ASSERT_TRUE(o3.ok());
  bs.finds = {(dir / "bad.toml").string()};
  auto bad = BackPath::create(bs, std::move(*o3));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("missing.flprt"), std::string::npos) << bad.error().message;
  std::filesystem::remove_all(dir);
}
