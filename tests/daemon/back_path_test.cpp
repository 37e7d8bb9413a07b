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
  const BackResult r = path->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, std::nullopt);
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
  EXPECT_TRUE(path->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, std::nullopt)
                  .drawn.empty());  // not asked
  path->captureNext();
  const BackResult r = path->process(BackFrame{tracking::viewOf(s.gray), at(2), 2, {}, {}}, &front, std::nullopt);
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
  EXPECT_TRUE(path->process(BackFrame{tracking::viewOf(s.gray), at(3), 3, {}, {}}, &front, std::nullopt)
                  .drawn.empty());  // once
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
  const BackResult r = path->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, degToRad(35));
  ASSERT_TRUE(r.sunLit) << r.note;
  EXPECT_TRUE(r.ephemeris);
  // Within the marker pose's error (the face's azimuth is kept, the elevation is exactly the ephemeris's).
  EXPECT_NEAR(radToDeg(std::asin(r.sunMarker.z())), 35.0, 1e-9);
  EXPECT_LT(radToDeg(angleBetween(r.sunMarker, dir(35))), 2.0);
  // Non-finite elevations are ignored (the face's own is drawn).
  const BackResult n = path->process(BackFrame{tracking::viewOf(s.gray), at(2), 2, {}, {}}, &front, NAN);
  EXPECT_FALSE(n.ephemeris);
  EXPECT_LT(radToDeg(angleBetween(n.sunMarker, dir(43))), 2.0);
}

TEST(BackPath, WithoutTheMarkerTheCameraPictureIsShownAlone) {
  const Scene s = tagScene();
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePath(s, &out);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  const LightEstimate front = sunIn(Vec3(0, -1, 0.2));
  ASSERT_TRUE(path->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, std::nullopt).markerFound);
  // The marker leaves the view: the last pose is not drawn again.
  const cv::Mat empty(480, 640, CV_8UC1, cv::Scalar(128));
  const BackResult r = path->process(BackFrame{tracking::viewOf(empty), at(2), 2, {}, {}}, &front, std::nullopt);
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
  const BackResult none = path->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, nullptr, std::nullopt);
  ASSERT_TRUE(none.markerFound);
  EXPECT_FALSE(none.sunLit);
  EXPECT_NE(none.note.find("overcast"), std::string::npos) << none.note;
  EXPECT_TRUE(none.presented);
  const LightEstimate diffuse = sunIn(Vec3(0, -1, 0.2), 0.9, true), weak = sunIn(Vec3(0, -1, 0.2), 0.1);
  EXPECT_FALSE(path->process(BackFrame{tracking::viewOf(s.gray), at(2), 2, {}, {}}, &diffuse, std::nullopt).sunLit);
  EXPECT_FALSE(path->process(BackFrame{tracking::viewOf(s.gray), at(3), 3, {}, {}}, &weak, std::nullopt).sunLit);
  const LightEstimate sun = sunIn(s.T_cam_tag.linear() * Vec3(0, 0.5, 0.86));
  const BackResult lit = path->process(BackFrame{tracking::viewOf(s.gray), at(4), 4, {}, {}}, &sun, std::nullopt);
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
  ASSERT_TRUE(single->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, std::nullopt).presented);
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
  const BackResult r = (*both)->process(BackFrame{tracking::viewOf(s.gray), at(1), 1, {}, {}}, &front, std::nullopt);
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

namespace {

// The tag printed at 0.85 / 0.04 under `lux` on its plane, as a gamma-2.2 back camera (f/2.2, C = 1) exposes it.
cv::Mat photometricTag(const Scene& s, double lux, double exposure_s, photometry::PixelEncoding& enc,
                       photometry::Exposure& e) {
  enc.response = *photometry::CameraResponse::gamma(2.2);
  e.exposure_s = exposure_s;
  e.fNumber = 2.2;
  const photometry::SensorCalibration C{1.0};
  auto code = [&](double rho) { return photometry::codeFromLuminance(rho * lux / kPi, enc, e, C)->code; };
  auto family = tracking::tagFamilyInfo("tag36h11");
  auto target = tracking::tagTarget(*family, 0, kTag, s.T_cam_tag);
  const double w = code(0.85), b = code(0.04);
  target->texture.convertTo(target->texture, CV_8U, (w - b) / 255.0, b);
  tracking::RenderSettings rs;
  rs.background = code(0.2);  // soil
  return tracking::renderScene(s.camera, {*target}, rs);
}

std::unique_ptr<BackPath> makePhotometricPath(const Scene& s, const output::SurfacelessOutput** out, bool known) {
  output::SurfacelessOptions oo;
  oo.width = s.camera.width;
  oo.height = s.camera.height;
  oo.readBack = true;
  auto o = output::SurfacelessOutput::create(oo);
  if (!o) return nullptr;
  *out = o->get();
  BackPathSettings bs;
  bs.camera = s.camera;
  bs.layout = tracking::singleTagLayout(0, kTag);
  bs.model = "column_drum";
  bs.bakeSamples = 64;
  bs.levelWindow = 1;
  auto p = cameraPhotometryFromKeys(known ? "gamma 2.2" : "unknown", 2.2, 1.0, "test", "back");
  EXPECT_TRUE(p.ok());
  bs.photometry = *p;
  auto path = BackPath::create(bs, std::move(*o));
  EXPECT_TRUE(path.ok()) << path.error().message;
  return path ? std::move(*path) : nullptr;
}

}  // namespace

// Issue 28: with the back camera's response known, the marker's cells measure the ground's light through the frame's
// exposure, the find is drawn through that exposure, and an auto-exposure step halves the find's linear signal in
// the same frame as the ground's (the measured light stays); unknown, the find is tone mapped alone and says why.
TEST(BackPath, ThePhotometricFindIsExposedLikeTheGroundAndFollowsAnExposureStep) {
  Scene s;
  s.T_cam_tag = tracking::lookAtTarget(2.0, degToRad(-45));  // cells of ~8 px
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePhotometricPath(s, &out, true);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  const LightEstimate sun = sunIn(s.T_cam_tag.linear() * Vec3(0.3, -0.4, 0.87).normalized());
  photometry::PixelEncoding enc;
  photometry::Exposure e;
  const cv::Mat bright = photometricTag(s, 40000, 2e-4, enc, e);
  const cv::Mat dim = photometricTag(s, 40000, 1e-4, enc, e);
  path->captureNext();
  const BackResult a =
      path->process(BackFrame{tracking::viewOf(bright), at(1), 1, {200, 1.0, std::nullopt}, {}}, &sun, std::nullopt);
  ASSERT_TRUE(a.markerFound) << a.note;
  EXPECT_EQ(a.photometry.display, "camera") << a.photometry.displayWhy;
  ASSERT_TRUE(a.photometry.groundLux.has_value()) << a.photometry.groundWhy;
  EXPECT_NEAR(*a.photometry.groundLux, 40000, 0.03 * 40000);
  EXPECT_EQ(a.photometry.levelSource, "marker");
  // A grey camera's cells: equal R, G, B in linear sRGB, the D65 white (6504 K).
  ASSERT_TRUE(a.photometry.groundCct_K.has_value());
  EXPECT_NEAR(*a.photometry.groundCct_K, 6504, 60);
  EXPECT_GT(a.photometry.shadowRatio, 0.05);
  EXPECT_LT(a.photometry.shadowRatio, 0.6);
  // The drawn sun + sky light the ground with what the cells read.
  EXPECT_NEAR(a.photometry.sunLux * 0.87 + a.photometry.skyLux, *a.photometry.groundLux, 0.05 * 40000);
  path->captureNext();
  const BackResult b =
      path->process(BackFrame{tracking::viewOf(dim), at(2), 2, {100, 1.0, std::nullopt}, {}}, &sun, std::nullopt);
  ASSERT_TRUE(b.photometry.groundLux.has_value()) << b.photometry.groundWhy;
  EXPECT_NEAR(*b.photometry.groundLux, *a.photometry.groundLux, 0.03 * 40000);
  ASSERT_FALSE(a.drawn.empty());
  ASSERT_FALSE(b.drawn.empty());
  // The find's pixels (where the drawn frame is not the camera's picture): half the linear signal, like the ground.
  double sumA = 0, sumB = 0;
  int n = 0;
  for (int y = 0; y < a.drawn.rows; ++y)
    for (int x = 0; x < a.drawn.cols; ++x) {
      const cv::Vec3b pa = a.drawn.at<cv::Vec3b>(y, x), pb = b.drawn.at<cv::Vec3b>(y, x);
      const int g = bright.at<std::uint8_t>(y, x);
      if (std::abs(pa[1] - g) < 12 || pa[1] < 40 || pa[1] > 250) continue;  // the picture, or too dark/clipped
      sumA += std::pow(pa[1] / 255.0, 2.2);
      sumB += std::pow(pb[1] / 255.0, 2.2);
      ++n;
    }
  ASSERT_GT(n, 200);
  EXPECT_NEAR(sumB / sumA, 0.5, 0.05);

  // The response unknown: Reinhard, and why.
  auto plain = makePhotometricPath(s, &out, false);
  const BackResult c =
      plain->process(BackFrame{tracking::viewOf(bright), at(1), 1, {200, 1.0, std::nullopt}, {}}, &sun, std::nullopt);
  ASSERT_TRUE(c.markerFound);
  EXPECT_EQ(c.photometry.display, "reinhard");
  EXPECT_NE(c.photometry.displayWhy.find("unknown"), std::string::npos) << c.photometry.displayWhy;
  EXPECT_FALSE(c.photometry.groundLux.has_value());
  // No exposure recorded: Reinhard too.
  auto noExposure = makePhotometricPath(s, &out, true);
  const BackResult d = noExposure->process(BackFrame{tracking::viewOf(bright), at(1), 1, {}, {}}, &sun, std::nullopt);
  EXPECT_EQ(d.photometry.display, "reinhard");
  EXPECT_NE(d.photometry.displayWhy.find("exposure"), std::string::npos) << d.photometry.displayWhy;
}

// A shaded face under a sunny ground (issue 28: the tarp): the face reads diffuse light, the ephemeris's sun is
// offered through the checked compass, and the marker decides. 90 klux on the marker (the clear sky's sun plus sky at
// 60°) draws the sun there; 8 klux (about the sky alone) keeps the overcast sky.
TEST(BackPath, AShadedFaceOverASunnyGroundDrawsTheEphemerisSunWhereTheMarkerReadsSunlight) {
  Scene s;
  s.T_cam_tag = tracking::lookAtTarget(2.0, degToRad(-45));
  const output::SurfacelessOutput* out = nullptr;
  auto path = makePhotometricPath(s, &out, true);
  if (!path) GTEST_SKIP() << "no EGL surfaceless display here";
  LightEstimate diffuse;
  diffuse.valid = true;
  diffuse.overcast = true;
  for (auto& c : diffuse.ambient.channel) c[0] = 100;
  const Vec3 sunMarker = Vec3(0.3, -0.4, 0.87).normalized();
  const Vec3 sunCam = s.T_cam_tag.linear() * sunMarker;  // the test's mounts: the front camera is the back one
  photometry::PixelEncoding enc;
  photometry::Exposure e;
  const cv::Mat sunny = photometricTag(s, 90000, 1e-4, enc, e);
  const BackResult a = path->process(BackFrame{tracking::viewOf(sunny), at(1), 1, {100, 1.0, std::nullopt}, sunCam},
                                     &diffuse, std::nullopt);
  ASSERT_TRUE(a.markerFound) << a.note;
  ASSERT_TRUE(std::isfinite(a.shadedSunTest));
  EXPECT_GT(a.shadedSunTest, 1.3);
  EXPECT_TRUE(a.sunFromMarker);
  EXPECT_TRUE(a.sunLit);
  EXPECT_LT(radToDeg(angleBetween(a.sunMarker, sunMarker)), 3.0);  // the tag's pose turns it back
  EXPECT_LT(a.photometry.shadowRatio, 0.5);                        // a real shadow
  const cv::Mat shaded = photometricTag(s, 8000, 1e-3, enc, e);
  const BackResult b = path->process(BackFrame{tracking::viewOf(shaded), at(2), 2, {1000, 1.0, std::nullopt}, sunCam},
                                     &diffuse, std::nullopt);
  ASSERT_TRUE(b.markerFound) << b.note;
  EXPECT_LT(b.shadedSunTest, 0.8);
  EXPECT_FALSE(b.sunFromMarker);
  EXPECT_FALSE(b.sunLit);
  EXPECT_EQ(b.photometry.shadowRatio, 1.0);  // overcast: no shadow to darken
  // Without the offer (no checked compass), a diffuse face is drawn overcast and nothing is tested.
  const BackResult c =
      path->process(BackFrame{tracking::viewOf(sunny), at(3), 3, {100, 1.0, std::nullopt}, {}}, &diffuse, std::nullopt);
  EXPECT_FALSE(c.sunLit);
  EXPECT_FALSE(std::isfinite(c.shadedSunTest));
}
