// The find placement (find.toml): parsing (the Euler convention, a quaternion, unknown keys, relative assets), the
// checks (below the ground, on its side, lying along y, implausible size, with their fixes), loadFind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "facelight/render/find_placement.hpp"
#include "facelight/render/procedural.hpp"
#include "facelight/render/test_scan.hpp"

namespace fp = facelight::prt;
namespace fm = facelight::mesh;
namespace fs = std::filesystem;
using facelight::Vec3;
using facelight::Vec3f;

namespace {

bool has(const std::vector<fp::PlacementIssue>& v, fp::PlacementIssue::Kind k, const std::string& part = "") {
  for (const auto& i : v)
    if (i.kind == k && i.message.find(part) != std::string::npos) return true;
  return false;
}

/// A 0.4 × 0.4 × 0.6 m "vessel" box standing on z = 0.
fm::Mesh standing() {
  fm::Mesh m = fm::box(Vec3f(-0.2f, -0.2f, 0), Vec3f(0.2f, 0.2f, 0.6f));
  m.name = "vessel";
  return m;
}

}  // namespace

TEST(FindPlacement, ParsesTheFullFormWithTheLayoutsEulerConvention) {
  auto p = fp::parsePlacement(R"(
name = "amphora 12"
asset = "finds/amphora.flprt"
[pose]
translation_m = [1.5, -0.25, 0]
rotation_rpy_deg = [0, 0, 90]
scale = 2
)",
                              "find.toml", "/site");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->name, "amphora 12");
  EXPECT_EQ(p->asset, fs::path("/site/finds/amphora.flprt"));
  EXPECT_EQ(p->scale, 2.0);
  // Yaw 90° about z: the model's x becomes the layout's y; scaled by 2, then translated.
  const Vec3 x = p->transform() * Vec3(1, 0, 0);
  EXPECT_NEAR(x.x(), 1.5, 1e-12);
  EXPECT_NEAR(x.y(), -0.25 + 2.0, 1e-12);
  // R = Rz(yaw)·Ry(pitch)·Rx(roll): roll 90 then yaw 90 takes the model's z to the layout's x... (Rx: z → −y; Rz: −y →
  // x).
  auto q = fp::parsePlacement("asset = \"a.flprt\"\n[pose]\nrotation_rpy_deg = [90, 0, 90]\n", "t", "");
  ASSERT_TRUE(q.ok());
  const Vec3 z = q->rotation * Vec3::UnitZ();
  EXPECT_NEAR(z.x(), 1.0, 1e-12);
  // The same as a quaternion (w, x, y, z); and the TOML it writes reads back to the same pose.
  auto r = fp::parsePlacement(
      "asset = \"a.flprt\"\n[pose]\nquaternion_wxyz = [0.7071067811865476, 0, 0, 0.7071067811865476]\n", "t", "");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->rotation.isApprox(p->rotation, 1e-12));
  auto back = fp::parsePlacement(fp::placementToml(*p), "written", "");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back->rotation.isApprox(p->rotation, 1e-6));
  EXPECT_TRUE(back->translation_m.isApprox(p->translation_m, 1e-6));
  // The defaults: identity pose, scale 1, an asset relative to nothing stays as given.
  auto d = fp::parsePlacement("asset = \"find.flprt\"\n", "t");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->asset, fs::path("find.flprt"));
  EXPECT_TRUE(d->transform().isApprox(Eigen::Affine3d::Identity()));
}

TEST(FindPlacement, RefusesWhatItCannotMeanWithTheLine) {
  auto err = [](const std::string& toml) {
    auto p = fp::parsePlacement(toml, "find.toml", "");
    return p.ok() ? std::string("(parsed)") : p.error().message;
  };
  EXPECT_NE(err("name = \"x\"\n").find("'asset' is missing"), std::string::npos);
  EXPECT_NE(err("asset = \"a\"\nrotation = [0, 0, 0]\n").find("find.toml:2: 'rotation' is not a key"),
            std::string::npos);
  EXPECT_NE(err("asset = \"a\"\n[pose]\ntranslation = [0, 0, 0]\n").find("'pose.translation' is not a key"),
            std::string::npos);
  EXPECT_NE(err("asset = \"a\"\n[pose]\ntranslation_m = [0, 0]\n").find("array of 3 numbers"), std::string::npos);
  EXPECT_NE(
      err("asset = \"a\"\n[pose]\nrotation_rpy_deg = [0, 0, 0]\nquaternion_wxyz = [1, 0, 0, 0]\n").find("not both"),
      std::string::npos);
  EXPECT_NE(err("asset = \"a\"\n[pose]\nscale = 0\n").find("must be > 0"), std::string::npos);
  EXPECT_NE(err("asset = \"a\"\n[pose]\nquaternion_wxyz = [0, 0, 0, 0]\n").find("is zero"), std::string::npos);
  EXPECT_NE(err("asset = \n").find("find.toml:1"), std::string::npos);
}

TEST(FindPlacementCheck, AWellPlacedFindSaysNothing) {
  fp::FindPlacement p;
  p.translation_m = Vec3(1, 2, 0);
  p.rotation = facelight::Quat(Eigen::AngleAxisd(1.0, Vec3::UnitZ()));
  EXPECT_TRUE(fp::checkPlacement(p, standing()).empty());
  EXPECT_TRUE(fp::checkPlacement(p, fm::makeTestScan().mesh).empty());
}

TEST(FindPlacementCheck, BelowTheGroundSaysHowFarToRaiseIt) {
  fp::FindPlacement p;
  p.translation_m = Vec3(0, 0, -0.25);
  const auto v = fp::checkPlacement(p, standing());
  ASSERT_TRUE(has(v, fp::PlacementIssue::Kind::BelowGround, "0.250 m below the ground"))
      << (v.empty() ? "" : v[0].message);
  EXPECT_TRUE(has(v, fp::PlacementIssue::Kind::BelowGround, "raise pose.translation_m's z by 0.250 (to 0.000)"));
  p.translation_m.z() = -0.005;  // within a scan's noise
  EXPECT_TRUE(fp::checkPlacement(p, standing()).empty());
}

TEST(FindPlacementCheck, OnItsSideAndLyingAlongY) {
  fp::FindPlacement p;
  p.rotation = facelight::Quat(Eigen::AngleAxisd(facelight::degToRad(90), Vec3::UnitX()));
  p.translation_m.z() = 0.2;
  EXPECT_TRUE(has(fp::checkPlacement(p, standing()), fp::PlacementIssue::Kind::OnItsSide, "90°"));
  // A y-up vessel read as z up: tall along its y.
  fm::Mesh lying = fm::box(Vec3f(-0.2f, -0.3f, 0), Vec3f(0.2f, 0.3f, 0.4f));
  const auto v = fp::checkPlacement(fp::FindPlacement{}, lying);
  EXPECT_TRUE(has(v, fp::PlacementIssue::Kind::LongestAxisHorizontal, "--up"));
  EXPECT_FALSE(has(v, fp::PlacementIssue::Kind::OnItsSide));
  // A flat square (a grey card) lies as it should: nothing said.
  EXPECT_TRUE(
      fp::checkPlacement(fp::FindPlacement{}, fm::box(Vec3f(-0.1f, -0.1f, 0), Vec3f(0.1f, 0.1f, 0.004f))).empty());
  // A wall stretch is long along x, not y: nothing said.
  EXPECT_TRUE(fp::checkPlacement(fp::FindPlacement{}, fm::wallStretch()).empty());
}

TEST(FindPlacementCheck, ImplausibleSizesSuggestTheUnit) {
  fm::Mesh mm = standing();
  for (auto& x : mm.positions) x *= 1000.0f;  // 600 "m": millimetres read as metres
  auto v = fp::checkPlacement(fp::FindPlacement{}, mm);
  EXPECT_TRUE(
      has(v, fp::PlacementIssue::Kind::TooLarge, "is it in millimetres or centimetres? re-bake with --unit mm (0.6 m)"))
      << v[0].message;
  fm::Mesh cm = standing();
  for (auto& x : cm.positions) x *= 100.0f;  // 60 m: centimetres
  v = fp::checkPlacement(fp::FindPlacement{}, cm);
  EXPECT_TRUE(has(v, fp::PlacementIssue::Kind::TooLarge, "--unit cm"));
  fm::Mesh tiny = standing();
  for (auto& x : tiny.positions) x *= 0.001f;  // 0.6 mm: metres baked with --unit mm
  v = fp::checkPlacement(fp::FindPlacement{}, tiny);
  EXPECT_TRUE(has(v, fp::PlacementIssue::Kind::TooSmall, "--unit m"));
  // The placement's scale counts.
  fp::FindPlacement scaled;
  scaled.scale = 200;
  EXPECT_TRUE(has(fp::checkPlacement(scaled, standing()), fp::PlacementIssue::Kind::TooLarge));
}

TEST(FindPlacement, LoadFindReadsTheTomlTheAssetAndChecks) {
  const fs::path d = fs::temp_directory_path() / ("facelight_place_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  fp::PrtAsset a;
  a.mesh = standing();
  fp::BakeSettings s;
  s.samples = 16;
  s.maxBand = 1;
  a.transfer = fp::bakeTransfer(a.mesh, s).value();
  ASSERT_TRUE(fp::writeAsset(a, d / "vessel.flprt").ok());
  std::ofstream(d / "find.toml") << "asset = \"vessel.flprt\"\n[pose]\ntranslation_m = [0.5, 0, -0.1]\n";
  auto f = fp::loadFind(d / "find.toml");
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->placement.name, "vessel");
  EXPECT_EQ(f->asset.mesh.vertexCount(), a.mesh.vertexCount());
  EXPECT_TRUE(has(f->issues, fp::PlacementIssue::Kind::BelowGround));
  std::ofstream(d / "gone.toml") << "asset = \"gone.flprt\"\n";
  auto g = fp::loadFind(d / "gone.toml");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("gone.toml"), std::string::npos);
  EXPECT_NE(g.error().message.find("gone.flprt"), std::string::npos);
  EXPECT_FALSE(fp::loadFind(d / "absent.toml").ok());
  fs::remove_all(d);
}
