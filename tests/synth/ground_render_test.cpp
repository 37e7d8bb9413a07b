// Oracles for the ground renderer (firmware/synth/ground_render.hpp): the Lambert sun term on a flat ground, the
// tag's geometry against tracking's projection and detector, a stone's shadow where the analytic ray puts it, the
// trench wall's shadow line and the pit's opening view factor against the closed form for a parallel rectangle, the
// SH sky irradiance and radiance against render/sh, a grey card's radiance against the closed form in the open and
// in a stone's shadow, a lamp's inverse square, and bit-identical output under any split of the rows.
#include "facelight/synth/ground_render.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <thread>

#include "facelight/render/sh_coeffs.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sky.hpp"
#include "facelight/render/sky_lighting.hpp"
#include "facelight/tracking/synthetic.hpp"
#include "facelight/tracking/tag_detector.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace facelight::synth {
namespace {

using tracking::CameraIntrinsics;

CameraIntrinsics camera640() { return tracking::pinholeFromFov(640, 360, degToRad(60)); }

/// T_marker_cam of a camera at `c` looking at `target` (OpenCV axes: x right, y down, z forward); `up` is the world
/// direction the image's top should face (must not be parallel to the view).
Iso3 lookAt(const Vec3& c, const Vec3& target, const Vec3& up = Vec3::UnitZ()) {
  const Vec3 f = (target - c).normalized();
  const Vec3 right = f.cross(up).normalized();
  Iso3 T = Iso3::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = f.cross(right);
  T.linear().col(2) = f;
  T.translation() = c;
  return T;
}

/// The radiance (R, G, B) of pixel (u, v) of a CV_32FC3 BGR image.
Vec3 rgbAt(const cv::Mat& img, int u, int v) {
  const auto& p = img.at<cv::Vec3f>(v, u);
  return {p[2], p[1], p[0]};
}

/// The pixel nearest to a marker-frame point, by tracking's own projection.
cv::Point pixelOf(const CameraIntrinsics& cam, const Iso3& T_marker_cam, const Vec3& p) {
  const Vec2 uv = cam.project(T_marker_cam.inverse() * p);
  return {static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y()))};
}

/// A sky of uniform radiance L0 (only L00): its irradiance on any upward plane is π L0.
ShRgb uniformSky(double L0) {
  ShRgb s;
  for (auto& ch : s.channel) ch[0] = L0 / 0.28209479177387814;  // L(ω) = c00 Y00 = L0
  return s;
}

GroundScene flatScene(const Vec3& albedo) {
  GroundScene s;
  s.soilAlbedo = albedo;
  return s;
}

const tracking::TagFamilyInfo& tag36h11() {
  static const tracking::TagFamilyInfo f = std::move(tracking::tagFamilyInfo("tag36h11")).value();
  return f;
}

// (1) A flat ground of constant albedo under the sun alone: L = ρ E cos θ / π in every pixel that sees the ground.
TEST(GroundRender, FlatGroundSunAloneIsLambert) {
  const Vec3 albedo(0.3, 0.2, 0.1);
  const double elevation = degToRad(40);
  GroundLighting light;
  light.sunVisible = true;
  light.sunDirection =
      Vec3(std::cos(elevation) * std::cos(0.7), std::cos(elevation) * std::sin(0.7), std::sin(elevation));
  light.sunIrradiance = Vec3(1.0, 0.9, 0.8);
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0.2, -1.5, 1.2), Vec3(0, 0, 0));
  const cv::Mat img = *renderGround(flatScene(albedo), light, cam, T, {});
  const Vec3 expected = (albedo.array() * light.sunIrradiance.array()).matrix() * std::sin(elevation) / kPi;
  int ground = 0;
  for (int v = 0; v < cam.height; v += 7)
    for (int u = 0; u < cam.width; u += 11) {
      const Ray r = pixelRay(cam, T, u, v - 0.5);  // the pixel's top edge looks down too: the whole pixel is ground
      if (r.direction.z() >= -1e-3) continue;
      ++ground;
      const Vec3 got = rgbAt(img, u, v);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], expected[k], 1e-4 * expected[k]) << u << "," << v;
    }
  EXPECT_GT(ground, 1000);
  // The sky is black (no SH) above the horizon: a level view's top row looks up.
  const Iso3 level = lookAt(Vec3(0, -1.5, 1.2), Vec3(0, 5, 1.2));
  const cv::Mat img2 = *renderGround(flatScene(albedo), light, cam, level, {});
  ASSERT_GT(pixelRay(cam, level, 320, 0).direction.z(), 0);
  EXPECT_EQ(rgbAt(img2, 320, 0), Vec3::Zero());
  EXPECT_GT(rgbAt(img2, 320, cam.height - 1).x(), 0);
}

// (2a) The renderer's pixel rays go through the tag's corners where tracking's projection puts them (also with lens
// distortion, which the renderer inverts itself).
TEST(GroundRender, PixelRaysMeetTrackingsProjection) {
  const GroundTag tag = *makeGroundTag(tag36h11(), 3, 0.16, Vec2(0.2, -0.1), degToRad(30));
  CameraIntrinsics cams[2] = {camera640(), camera640()};
  cams[1].distortion = {-0.12, 0.03, 0.001, -0.0005, 0.0};
  for (const CameraIntrinsics& cam : cams) {
    const Iso3 T = lookAt(Vec3(0.5, -0.6, 0.7), Vec3(0.1, 0, 0));
    for (const Vec3& corner : tagCornersInMarker(tag)) {
      const Vec2 uv = cam.project(T.inverse() * corner);
      const Ray r = pixelRay(cam, T, uv.x(), uv.y());
      const Vec3 hit = r.origin - r.origin.z() / r.direction.z() * r.direction;
      EXPECT_LT((hit - corner).norm(), 1e-9) << "corner " << corner.transpose();
    }
  }
  // The corners in the marker frame are tracking's tagCornerPoints through T_marker_tag.
  const auto c = tracking::tagCornerPoints(0.16);
  const auto m = tagCornersInMarker(tag);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_LT((tagPose(tag) * c[i] - m[i]).norm(), 1e-15);
}

// (2b) tracking's AprilTag detector finds the tag in the encoded frame, corners within 1 px of the projection.
TEST(GroundRender, DetectorFindsTheRenderedTag) {
  Result<tracking::AprilTagDetector> det = tracking::AprilTagDetector::create({});
  ASSERT_TRUE(det.ok()) << det.error().message;
  GroundScene scene = *defaultSiteScene(7);
  std::erase_if(scene.stones, [](const GroundStone& st) { return st.centre.head<2>().norm() < 0.8; });
  scene.tags.push_back(*makeGroundTag(tag36h11(), 5, 0.12, Vec2(-0.35, 0.25), degToRad(-25)));
  const GroundLighting light = *skyLighting(Vec3(0.3, -0.6, 0.75).normalized(), 3.0, 0.0);
  const CameraIntrinsics cam = camera640();
  struct View {
    Vec3 camera, target;
    double noise;
  };
  const View views[] = {{Vec3(0.0, -0.7, 0.9), Vec3(-0.1, 0.1, 0), 0.0},
                        {Vec3(0.45, -0.5, 0.6), Vec3(-0.1, 0.05, 0), 2.0 / 255}};
  for (const View& view : views) {
    const Iso3 T = lookAt(view.camera, view.target);
    const cv::Mat rad = *renderGround(scene, light, cam, T, {});
    double maxR = 0;
    cv::minMaxLoc(rad.reshape(1), nullptr, &maxR);
    SensorSettings sensor;
    sensor.gain = 0.9 / maxR;
    sensor.readNoise = view.noise;
    sensor.fullWell_e = view.noise > 0 ? 5000 : 0;
    sensor.noiseSeed = 11;
    const cv::Mat frame = *encodeFrame(rad, sensor);
    Result<tracking::TagDetections> d = det->detect(tracking::viewOf(frame), Timestamp{});
    ASSERT_TRUE(d.ok()) << d.error().message;
    int found = 0;
    for (const GroundTag& tag : scene.tags) {
      for (const tracking::TagDetection& t : d->tags) {
        if (t.id != tag.id) continue;
        ++found;
        const auto corners = tagCornersInMarker(tag);
        for (std::size_t i = 0; i < 4; ++i) {
          const Vec2 truth = cam.project(T.inverse() * corners[i]);
          EXPECT_LT((t.corners[i] - truth).norm(), 1.0) << "tag " << tag.id << " corner " << i << " at "
                                                        << truth.transpose() << " found " << t.corners[i].transpose();
        }
      }
    }
    EXPECT_EQ(found, 2) << "both tags detected from " << view.camera.transpose();
  }
}

// (3) A stone's shadow: the point where the ray from the stone's centre along −l meets z = 0 lacks exactly the sun's
// term; its mirror image on the sun side and a point beyond the shadow's far end have it.
TEST(GroundRender, StoneShadowFallsWhereTheRayFromItsCentreMeetsTheGround) {
  const double albedo = 0.3, e = degToRad(25), eSky = 0.1;
  GroundScene scene = flatScene(Vec3::Constant(albedo));
  GroundStone stone;
  stone.centre = Vec3(0, 0, 0.06);  // partly buried: 0.06 < 0.1
  stone.radii = Vec3::Constant(0.1);
  scene.stones.push_back(stone);
  GroundLighting light;
  light.sunVisible = true;
  light.sunDirection = Vec3(std::cos(e), 0, std::sin(e));
  light.sunIrradiance = Vec3::Ones();
  light.skyRadiance = uniformSky(eSky / kPi);
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(-0.2, 0, 2.0), Vec3(-0.2, 0, 0), Vec3::UnitY());
  const cv::Mat img = *renderGround(scene, light, cam, T, {});
  const Vec3 shadow = stone.centre - stone.centre.z() / light.sunDirection.z() * light.sunDirection;
  ASSERT_NEAR(shadow.z(), 0, 1e-15);
  const Vec3 mirror(-shadow.x(), 0, 0);  // the same distance from the stone on the sun side: the same occlusion
  const cv::Point ps = pixelOf(cam, T, shadow), pm = pixelOf(cam, T, mirror);
  const double sunTerm = albedo * std::sin(e) / kPi;
  const double inShadow = rgbAt(img, ps.x, ps.y).x(), lit = rgbAt(img, pm.x, pm.y).x();
  EXPECT_LE(inShadow, albedo * eSky / kPi * (1 + 1e-6));  // sky only (less its occlusion by the stone)
  EXPECT_GT(inShadow, 0.5 * albedo * eSky / kPi);
  EXPECT_NEAR(lit - inShadow, sunTerm, 0.02 * sunTerm);
  // The shadow's far end along −x is at the centre's image ± r / sin e: beyond it, the ground is lit.
  const Vec3 beyond(shadow.x() - stone.radii.x() / std::sin(e) - 0.05, 0, 0);
  const cv::Point pb = pixelOf(cam, T, beyond);
  EXPECT_GT(rgbAt(img, pb.x, pb.y).x(), sunTerm);
  // With the sun turned off the two points differ only by the occlusion's asymmetry (none: mirror images).
  light.sunVisible = false;
  const cv::Mat dark = *renderGround(scene, light, cam, T, {});
  EXPECT_NEAR(rgbAt(dark, ps.x, ps.y).x(), inShadow, 1e-6);
}

// (4) The trench: a low sun across it shadows the pit floor up to y0 + depth / tan e; beyond, the floor is lit.
TEST(GroundRender, TrenchWallShadowsThePitFloor) {
  const double albedo = 0.3, e = degToRad(30), depth = 0.5;
  GroundScene scene = flatScene(Vec3::Constant(albedo));
  scene.trench = {true, -0.5, 0.5, 1.0, 2.0, depth, 0.8};
  GroundLighting light;
  light.sunVisible = true;
  light.sunDirection = Vec3(0, -std::cos(e), std::sin(e));  // from −y, across the trench
  light.sunIrradiance = Vec3::Ones();
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0, 1.5, 3.0), Vec3(0, 1.5, 0), Vec3::UnitY());
  const cv::Mat img = *renderGround(scene, light, cam, T, {});
  const double edge = 1.0 + depth / std::tan(e);  // 1.866 m
  const double litFloor = 0.8 * albedo * std::sin(e) / kPi;
  for (double y : {1.1, 1.4, edge - 0.04}) {
    const cv::Point p = pixelOf(cam, T, Vec3(0.1, y, -depth));
    EXPECT_EQ(rgbAt(img, p.x, p.y).x(), 0.0f) << "floor at y " << y << " is in the wall's shadow";
  }
  for (double y : {edge + 0.04, 1.95}) {
    const cv::Point p = pixelOf(cam, T, Vec3(-0.1, y, -depth));
    EXPECT_NEAR(rgbAt(img, p.x, p.y).x(), litFloor, 1e-6) << "floor at y " << y << " is lit";
  }
  // The ground beyond the trench is lit; the far wall (facing the sun) too; the near wall faces away: black.
  const cv::Point g = pixelOf(cam, T, Vec3(0, 2.3, 0));
  EXPECT_NEAR(rgbAt(img, g.x, g.y).x(), albedo * std::sin(e) / kPi, 1e-6);
  // The same floor with the sun from +y: the other wall's shadow, mirrored.
  light.sunDirection = Vec3(0, std::cos(e), std::sin(e));
  const cv::Mat img2 = *renderGround(scene, light, cam, T, {});
  const cv::Point a = pixelOf(cam, T, Vec3(0.1, 3.0 - edge + 0.04, -depth));
  const cv::Point b = pixelOf(cam, T, Vec3(0.1, 3.0 - edge - 0.04, -depth));
  EXPECT_EQ(rgbAt(img2, a.x, a.y).x(), 0.0f);
  EXPECT_NEAR(rgbAt(img2, b.x, b.y).x(), litFloor, 1e-6);
}

// (4b) The pit's openness at the floor's centre equals the closed-form view factor of a parallel rectangle
// (Howell's catalogue B-5, differential area to a parallel rectangle through its normal at a corner, four times).
TEST(GroundRender, PitOpennessMatchesTheParallelRectangleViewFactor) {
  const double albedo = 0.3, depth = 0.5, hx = 0.5, hy = 0.7, e0 = 2.0;
  GroundScene scene = flatScene(Vec3::Constant(albedo));
  scene.trench = {true, -hx, hx, 1.5 - hy, 1.5 + hy, depth, 1.0};
  GroundLighting light;
  light.skyRadiance = uniformSky(e0 / kPi);
  const CameraIntrinsics cam = camera640();  // principal point (319.5, 179.5): the centre ray is between pixels
  const Iso3 T = lookAt(Vec3(0, 1.5, 3.0), Vec3(0, 1.5, 0), Vec3::UnitY());
  GroundRenderSettings rs;
  rs.supersample = 1;
  const cv::Mat img = *renderGround(scene, light, cam, T, rs);
  const auto corner = [](double a, double b, double c) {
    const double A = a / c, B = b / c;
    const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
    return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
  };
  // Pixel (320, 180)'s ray meets the floor at a known point: its view factor by the closed form, four corner parts.
  const Ray r = pixelRay(cam, T, 320, 180);
  const Vec3 p = r.origin + (-depth - r.origin.z()) / r.direction.z() * r.direction;
  const double dx0 = p.x() + hx, dx1 = hx - p.x(), dy0 = p.y() - (1.5 - hy), dy1 = 1.5 + hy - p.y();
  const double F =
      corner(dx0, dy0, depth) + corner(dx1, dy0, depth) + corner(dx0, dy1, depth) + corner(dx1, dy1, depth);
  EXPECT_GT(F, 0.3);
  EXPECT_LT(F, 0.9);
  EXPECT_NEAR(rgbAt(img, 320, 180).x(), albedo * e0 * F / kPi, 1e-6);
  // Outside the trench the ground sees the whole sky.
  const cv::Point g = pixelOf(cam, T, Vec3(0.8, 1.5, 0));
  EXPECT_NEAR(rgbAt(img, g.x, g.y).x(), albedo * e0 / kPi, 1e-6);
}

// (5) Determinism: two renders are identical, and any split of the rows (one thread or two) gives the same bytes.
TEST(GroundRender, DeterministicAndRowSplitInvariant) {
  GroundScene scene = *defaultSiteScene(3);
  GroundLighting light = *skyLighting(Vec3(0.5, -0.4, 0.5).normalized(), 3.5, 0.2);
  light.lamp.present = true;
  light.lamp.position_m = Vec3(0.5, 0.3, 1.2);
  light.lamp.intensity = Vec3(2, 1.8, 1.5);
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0.3, -1.0, 1.4), Vec3(0, 1.2, 0));
  GroundRenderSettings rs;
  rs.jitter = true;
  const cv::Mat a = *renderGround(scene, light, cam, T, rs);
  const cv::Mat b = *renderGround(scene, light, cam, T, rs);
  const auto same = [](const cv::Mat& x, const cv::Mat& y) {
    return x.size() == y.size() && x.type() == y.type() && std::memcmp(x.data, y.data, x.total() * x.elemSize()) == 0;
  };
  EXPECT_TRUE(same(a, b));
  cv::Mat split(cam.height, cam.width, CV_32FC3, cv::Scalar::all(-1));
  for (auto [r0, r1] : {std::pair{0, 97}, std::pair{97, 250}, std::pair{250, 360}})
    ASSERT_TRUE(renderGroundRows(scene, light, cam, T, rs, r0, r1, split).ok());
  EXPECT_TRUE(same(a, split));
  cv::Mat threaded(cam.height, cam.width, CV_32FC3, cv::Scalar::all(-1));
  std::thread t1([&] { (void)renderGroundRows(scene, light, cam, T, rs, 0, 181, threaded); });
  std::thread t2([&] { (void)renderGroundRows(scene, light, cam, T, rs, 181, 360, threaded); });
  t1.join();
  t2.join();
  EXPECT_TRUE(same(a, threaded));
  // The frame shows every part of the scene: sky, soil, the pit, stones (a render that is all one value is a defect).
  double lo = 0, hi = 0;
  cv::minMaxLoc(a.reshape(1), &lo, &hi);
  EXPECT_GT(hi, 5 * lo + 1e-3);
  SensorSettings s;
  s.gain = 0.8 / hi;
  s.readNoise = 3.0 / 255;
  s.fullWell_e = 4000;
  s.noiseSeed = 5;
  s.motionBlur_px = 6;
  s.motionBlurAngle = 0.3;
  const cv::Mat fa = *encodeFrame(a, s), fb = *encodeFrame(split, s);
  EXPECT_TRUE(same(fa, fb));
  s.noiseSeed = 6;
  EXPECT_FALSE(same(fa, *encodeFrame(a, s)));
  // A different soil seed is a different ground.
  const cv::Mat c = *renderGround(*defaultSiteScene(4), light, cam, T, rs);
  EXPECT_FALSE(same(a, c));
}

// (6) The sky's ambient on an upward ground is the SH irradiance formula (render/sh), and a pixel looking up shows
// the SH radiance along its ray.
TEST(GroundRender, SkyAmbientIsTheShIrradianceOfTheSky) {
  const Vec3 albedo(0.3, 0.25, 0.2);
  GroundLighting light = *skyLighting(Vec3(0.6, 0.2, 0.5).normalized(), 3.0, 0.3);
  ASSERT_TRUE(light.sunVisible);
  light.sunVisible = false;  // the sky alone
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0, -2, 1.0), Vec3(0, 2, 0.6));  // looks almost level: sky above, ground below
  GroundRenderSettings rs;
  rs.supersample = 1;
  const cv::Mat img = *renderGround(flatScene(albedo), light, cam, T, rs);
  const Vec3 up(0, 0, 1);
  int checkedGround = 0, checkedSky = 0;
  for (int v = 0; v < cam.height; v += 9)
    for (int u = 0; u < cam.width; u += 13) {
      const Ray r = pixelRay(cam, T, u, v);
      const Vec3 got = rgbAt(img, u, v);
      for (std::size_t k = 0; k < 3; ++k) {
        const auto& c = light.skyRadiance.channel[k];
        const double expected = r.direction.z() < 0 ? albedo[static_cast<int>(k)] * sh::evalIrradiance(c, up) / kPi
                                                    : std::max(0.0, sh::evalSum(c, r.direction));
        ASSERT_NEAR(got[static_cast<int>(k)], expected, 1e-4 * std::abs(expected) + 1e-7) << u << "," << v;
      }
      ++(r.direction.z() < 0 ? checkedGround : checkedSky);
    }
  EXPECT_GT(checkedGround, 200);
  EXPECT_GT(checkedSky, 200);
  // skyLighting's mix: fraction 1 is the CIE overcast sky's SH with no sun.
  const GroundLighting over = *skyLighting(Vec3(0.6, 0.2, 0.5).normalized(), 3.0, 1.0);
  EXPECT_FALSE(over.sunVisible);
  sky::SkyParams po;
  po.sunDirection = Vec3(0.6, 0.2, 0.5).normalized();
  po.condition = sky::SkyCondition::Overcast;
  const sky::Sky overcast = *sky::Sky::create(po);
  const ShRgb ref = sh::toShRgb(sky::projectSky(overcast, sky::fullPlan(overcast, 2)).skyRadiance);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(over.skyRadiance.channel[k][i], ref.channel[k][i]);
}

// The point where pixel (u, v)'s ray meets the ground z = 0 (the ray must look down).
Vec3 groundPoint(const CameraIntrinsics& cam, const Iso3& T, double u, double v) {
  const Ray r = pixelRay(cam, T, u, v);
  return r.origin - r.origin.z() / r.direction.z() * r.direction;
}

/// Is the marker-frame ground point inside the card, `margin` metres in from its edges?
bool insideCard(const GroundCard& c, const Vec3& p, double margin) {
  const double dx = p.x() - c.centre.x(), dy = p.y() - c.centre.y();
  const double xc = std::cos(c.yaw) * dx + std::sin(c.yaw) * dy, yc = -std::sin(c.yaw) * dx + std::cos(c.yaw) * dy;
  return std::abs(xc) < 0.5 * c.size_m - margin && std::abs(yc) < 0.5 * c.size_m - margin;
}

// A grey card in the open (no stones): every pixel wholly on it is 0.18/π · (E_sun cos θ + E_sky(up)) — the sun's
// Lambert term and the sky's SH irradiance on an upward plane (render/sh's evalIrradiance, not the renderer's), the
// openness 1 — and the soil around it is not the card.
TEST(GroundRender, GreyCardInTheOpenIsLambertUnderSunAndSky) {
  const Vec3 sun = Vec3(0.5, -0.4, 0.6).normalized();
  const GroundLighting light = *skyLighting(sun, 3.0, 0.0);
  ASSERT_TRUE(light.sunVisible);
  GroundScene scene = flatScene(Vec3(0.3, 0.25, 0.2));
  GroundCard card;
  card.centre = Vec2(0.1, -0.05);
  card.yaw = 0.3;
  scene.cards.push_back(card);
  ASSERT_DOUBLE_EQ(card.albedo.x(), 0.18);  // the default: a neutral 18 % grey
  ASSERT_DOUBLE_EQ(card.size_m, 0.20);
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0.3, -1.2, 1.1), Vec3(0.1, -0.05, 0));
  const cv::Mat img = *renderGround(scene, light, cam, T, {});
  const Vec3 up(0, 0, 1);
  Vec3 expected;
  for (std::size_t k = 0; k < 3; ++k)
    expected[static_cast<int>(k)] =
        0.18 / kPi *
        (light.sunIrradiance[static_cast<int>(k)] * sun.z() + sh::evalIrradiance(light.skyRadiance.channel[k], up));
  int onCard = 0, offCard = 0;
  for (int v = 0; v < cam.height; v += 3)
    for (int u = 0; u < cam.width; u += 3) {
      if (pixelRay(cam, T, u, v - 0.5).direction.z() >= -1e-3) continue;
      bool whole = true, none = true;
      for (const double du : {-0.5, 0.5})
        for (const double dv : {-0.5, 0.5}) {
          const Vec3 p = groundPoint(cam, T, u + du, v + dv);
          whole = whole && insideCard(card, p, 1e-4);
          none = none && !insideCard(card, p, -1e-4);
        }
      const Vec3 got = rgbAt(img, u, v);
      if (whole) {
        ++onCard;
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(got[k], expected[k], 1e-5 * expected[k]) << u << "," << v;
      } else if (none) {
        ++offCard;
        ASSERT_GT(std::abs(got.x() - expected.x()), 0.05 * expected.x()) << "the soil (0.3 red) is not the card";
      }
    }
  EXPECT_GT(onCard, 300);
  EXPECT_GT(offCard, 3000);
  // The corners: counter-clockwise from (−h, −h) turned by the yaw.
  const auto c = cardCornersInMarker(card);
  EXPECT_NEAR((c[0] - Vec3(0.1, -0.05, 0)).norm(), 0.1 * std::sqrt(2.0), 1e-12);
  EXPECT_GT((c[1] - c[0]).cross(c[2] - c[1]).z(), 0);
  EXPECT_NEAR((c[1] - c[0]).normalized().dot(Vec3(std::cos(0.3), std::sin(0.3), 0)), 1, 1e-12);
}

// A card in a stone's shadow gets the sky term alone, 0.18/π · E_sky(up) · O, O the stone's documented openness
// 1 − (n·ŵ)(r/|w|)² · (fraction above ground); its mirror image on the sun's side gets the sun's Lambert term too.
TEST(GroundRender, GreyCardInAStonesShadowGetsOnlyTheSky) {
  const double e = degToRad(25);
  const Vec3 sun(std::cos(e), 0, std::sin(e));
  const GroundLighting light = *skyLighting(sun, 3.0, 0.0);
  ASSERT_TRUE(light.sunVisible);
  GroundScene scene = flatScene(Vec3::Constant(0.3));
  GroundStone stone;
  stone.centre = Vec3(0, 0, 0.06);
  stone.radii = Vec3::Constant(0.1);
  scene.stones.push_back(stone);
  GroundCard shaded, lit;
  shaded.size_m = lit.size_m = 0.06;
  shaded.centre = Vec2(-0.22, 0);  // the shadow's ellipse: x ∈ [−0.37, 0.11], |y| < 0.1 (centre −0.06/tan e)
  lit.centre = Vec2(0.22, 0);
  scene.cards = {shaded, lit};
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0, 0, 1.5), Vec3(0, 0, 0), Vec3::UnitY());
  GroundRenderSettings rs;
  rs.supersample = 1;  // the openness exact at the pixel's one sample
  const cv::Mat img = *renderGround(scene, light, cam, T, rs);
  const double above = (0.06 + 0.1) / 0.2;
  int checked[2] = {0, 0};
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Vec3 p = groundPoint(cam, T, u, v);
      for (int which = 0; which < 2; ++which) {
        const GroundCard& c = which == 0 ? shaded : lit;
        if (!insideCard(c, p, 1e-4)) continue;
        const Vec3 w = stone.centre - p;
        const double openness = 1 - (w.z() / w.norm()) * (0.01 / w.squaredNorm()) * above;
        const Vec3 got = rgbAt(img, u, v);
        for (std::size_t k = 0; k < 3; ++k) {
          const int i = static_cast<int>(k);
          const double skyTerm = sh::evalIrradiance(light.skyRadiance.channel[k], Vec3::UnitZ()) * openness;
          const double want = 0.18 / kPi * (skyTerm + (which == 1 ? light.sunIrradiance[i] * std::sin(e) : 0.0));
          ASSERT_NEAR(got[i], want, 1e-5 * want) << (which == 0 ? "shaded " : "lit ") << u << "," << v;
        }
        ++checked[which];
      }
    }
  EXPECT_GT(checked[0], 200);
  EXPECT_GT(checked[1], 200);
  // The same light through the renderer's point queries (what the session's truth reports).
  EXPECT_FALSE(sunReachesGround(scene, light, shaded.centre));
  EXPECT_TRUE(sunReachesGround(scene, light, lit.centre));
  const Vec3 w = stone.centre - Vec3(shaded.centre.x(), shaded.centre.y(), 0);
  EXPECT_NEAR(groundOpenness(scene, shaded.centre), 1 - (w.z() / w.norm()) * (0.01 / w.squaredNorm()) * above, 1e-12);
  EXPECT_DOUBLE_EQ(groundOpenness(flatScene(Vec3::Constant(0.3)), shaded.centre), 1.0);
  const Vec3 eUp = skyIrradianceUp(light);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(eUp[static_cast<int>(k)], sh::evalIrradiance(light.skyRadiance.channel[k], Vec3::UnitZ()),
                1e-9 * eUp[static_cast<int>(k)]);
}

// The default site: its one real card (0.20 m, 0.18 grey) and the virtual card's spot, both clear of the stones (by
// their largest radius), the tag and the trench, for many seeds, and of the shadow of the 0.40-m column drum the
// daemon stands on the tag under the session's sun (from (0.72, 0.70) in the ground plane: the shadow's axis runs
// through the origin the other way; a card's half diagonal plus the drum's radius from it, or on the sun's side).
TEST(GroundRender, DefaultSiteKeepsTheCardSpotsClear) {
  const GroundCard real = defaultRealCard(), virt = defaultVirtualCard();
  EXPECT_DOUBLE_EQ(real.size_m, virt.size_m);
  const Vec2 shadow = -Vec2(0.72, 0.70).normalized();
  for (const GroundCard& c : {real, virt}) {
    const double reach = 0.5 * std::sqrt(2.0) * c.size_m;
    const double across = std::abs(shadow.x() * c.centre.y() - shadow.y() * c.centre.x());
    const double along = shadow.dot(c.centre);
    EXPECT_TRUE(across > 0.40 + reach || along < -(0.40 + reach)) << c.centre.transpose();
  }
  EXPECT_EQ(real.albedo, Vec3::Constant(0.18));
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const GroundScene s = *defaultSiteScene(seed);
    ASSERT_EQ(s.cards.size(), 1u);
    EXPECT_EQ(s.cards[0].centre, real.centre);
    EXPECT_DOUBLE_EQ(s.cards[0].size_m, 0.20);
    EXPECT_GE(s.stones.size(), 3u);
    for (const GroundCard& c : {real, virt}) {
      const double reach = 0.5 * std::sqrt(2.0) * c.size_m;  // the card's half diagonal
      EXPECT_GT(c.centre.norm() - reach, 0.5 * 0.16 * 10 / 8 * std::sqrt(2.0)) << "clear of the tag's white border";
      EXPECT_LT(c.centre.y() + reach, s.trench.y0) << "clear of the trench";
      for (const GroundStone& st : s.stones)
        EXPECT_GT((st.centre.head<2>() - c.centre).norm(), reach + st.radii.maxCoeff() + 0.05) << "seed " << seed;
    }
  }
  // A bad card is refused.
  GroundScene bad = flatScene(Vec3::Constant(0.3));
  bad.cards.push_back(real);
  bad.cards.back().size_m = 0;
  EXPECT_FALSE(renderGround(bad, {}, camera640(), lookAt(Vec3(0, -1, 1), Vec3(0, 0, 0))).ok());
  bad.cards.back().size_m = 0.2;
  bad.cards.back().albedo = Vec3(0.2, 1.5, 0.2);
  EXPECT_FALSE(renderGround(bad, {}, camera640(), lookAt(Vec3(0, -1, 1), Vec3(0, 0, 0))).ok());
}

// A point lamp over the ground: E = I cos θ / d² under it, and a stone between shadows it.
TEST(GroundRender, LampIsInverseSquareWithItsShadow) {
  const double albedo = 0.4, h = 1.5, I = 3.0;
  GroundScene scene = flatScene(Vec3::Constant(albedo));
  GroundLighting light;
  light.lamp.present = true;
  light.lamp.position_m = Vec3(0, 0, h);
  light.lamp.intensity = Vec3::Constant(I);
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0.0, -1.2, 1.0), Vec3(0, 0.2, 0));
  GroundRenderSettings rs;
  rs.supersample = 1;
  const cv::Mat img = *renderGround(scene, light, cam, T, rs);
  for (const Vec2& xy : {Vec2(0, 0), Vec2(0.4, 0.3), Vec2(-0.5, 0.6)}) {
    const cv::Point px = pixelOf(cam, T, Vec3(xy.x(), xy.y(), 0));
    const Ray r = pixelRay(cam, T, px.x, px.y);
    const Vec3 p = r.origin - r.origin.z() / r.direction.z() * r.direction;
    const double d2 = (light.lamp.position_m - p).squaredNorm();
    const double expected = albedo * I * (h / std::sqrt(d2)) / d2 / kPi;
    EXPECT_NEAR(rgbAt(img, px.x, px.y).x(), expected, 1e-5 * expected);
  }
  GroundStone stone;
  stone.centre = Vec3(0.3, 0.3, 0.75);  // floating, halfway between the lamp and (0.6, 0.6, 0)
  stone.radii = Vec3::Constant(0.05);
  scene.stones.push_back(stone);
  const cv::Mat shadowed = *renderGround(scene, light, cam, T, rs);
  const cv::Point q = pixelOf(cam, T, Vec3(0.6, 0.6, 0));
  EXPECT_EQ(rgbAt(shadowed, q.x, q.y).x(), 0.0f);
  EXPECT_GT(rgbAt(img, q.x, q.y).x(), 0.0f);
}

// Bad inputs are errors, not garbage.
TEST(GroundRender, RejectsBadInput) {
  const CameraIntrinsics cam = camera640();
  const Iso3 T = lookAt(Vec3(0, -1, 1), Vec3(0, 0, 0));
  GroundScene scene = flatScene(Vec3::Constant(0.3));
  GroundLighting light;
  cv::Mat out(cam.height, cam.width, CV_32FC3);
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 10, 5, out).ok());
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 0, 361, out).ok());
  cv::Mat wrong(10, 10, CV_32FC3);
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 0, 1, wrong).ok());
  GroundRenderSettings rs;
  rs.supersample = 0;
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, rs, 0, 1, out).ok());
  light.sunVisible = true;
  light.sunDirection = Vec3(0, 0, 2);
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 0, 1, out).ok());
  light = {};
  scene.trench = {true, 1, 0, 0, 1, 0.5, 1};
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 0, 1, out).ok());
  scene.trench = {};
  scene.stones.push_back({Vec3(0, 0, 0), Vec3(0.1, 0, 0.1), 0, Vec3::Constant(0.3)});
  EXPECT_FALSE(renderGroundRows(scene, light, cam, T, {}, 0, 1, out).ok());
  EXPECT_FALSE(makeGroundTag(tag36h11(), 100000, 0.16, Vec2(0, 0), 0).ok());
  EXPECT_FALSE(makeGroundTag(tag36h11(), 0, -1, Vec2(0, 0), 0).ok());
  EXPECT_FALSE(skyLighting(Vec3(0, 0, 1), 3, 1.5).ok());
  EXPECT_FALSE(skyLighting(Vec3(0, 0, 0), 3, 0).ok());
  EXPECT_FALSE(encodeFrame(cv::Mat(4, 4, CV_8UC3), {}).ok());
  SensorSettings s;
  s.gamma = 0.5;
  EXPECT_FALSE(encodeFrame(cv::Mat(4, 4, CV_32FC3, cv::Scalar::all(0)), s).ok());
}

// The encoding: pixel = round(255 clamp(gain L)^(1/γ)), clipping at both ends.
TEST(GroundRender, EncodeIsGainGammaClip) {
  cv::Mat rad(1, 5, CV_32FC3);
  const float values[5] = {-0.1f, 0.0f, 0.02f, 0.3f, 2.0f};
  for (int i = 0; i < 5; ++i) rad.at<cv::Vec3f>(0, i) = cv::Vec3f(values[i], values[i] * 0.5f, values[i] * 0.25f);
  SensorSettings s;
  s.gain = 1.5;
  s.gamma = 2.2;
  const cv::Mat f = *encodeFrame(rad, s);
  for (int i = 0; i < 5; ++i)
    for (int c = 0; c < 3; ++c) {
      const double lin = std::clamp(s.gain * rad.at<cv::Vec3f>(0, i)[c], 0.0, 1.0);
      const double expected = std::round(255 * std::pow(lin, 1 / s.gamma));
      EXPECT_EQ(f.at<cv::Vec3b>(0, i)[c], expected) << i << "," << c;
    }
}

// The read noise is Gaussian of the set σ (in [0, 1] units), with zero mean, and depends on the seed.
TEST(GroundRender, ReadNoiseHasItsSigma) {
  const cv::Mat rad(200, 300, CV_32FC3, cv::Scalar::all(0.5));
  SensorSettings s;
  s.gamma = 1;
  s.readNoise = 0.02;
  s.noiseSeed = 3;
  const cv::Mat f = *encodeFrame(rad, s);
  double sum = 0, sum2 = 0, beyond3 = 0;
  const int count = f.rows * f.cols * 3;
  for (int r = 0; r < f.rows; ++r)
    for (int i = 0; i < f.cols * 3; ++i) {
      const double e = f.ptr<std::uint8_t>(r)[i] / 255.0 - 0.5;
      sum += e;
      sum2 += e * e;
      if (std::abs(e) > 3 * s.readNoise) ++beyond3;
    }
  const double mean = sum / count, sigma = std::sqrt(sum2 / count - mean * mean);
  EXPECT_NEAR(mean, 0, 5e-4);
  // σ² = read² + the 8-bit quantisation's 1/(12·255²).
  EXPECT_NEAR(sigma, std::sqrt(0.02 * 0.02 + 1 / (12.0 * 255 * 255)), 0.02 * 0.03);
  EXPECT_NEAR(beyond3 / count, 0.0027, 0.001);  // a Gaussian's tails, not a uniform's
}

}  // namespace
}  // namespace facelight::synth
