// render/prt transfer against closed forms (numerics.md §2 "Analytic tests"), the white furnace, and determinism.
// Under constant radiance 1 the lighting is L_00 = 2√π and nothing else, so L_o = 2√π · T_00 (ρ = 1 for 1-channel
// transfer) equals (1/π) ∫ V max(n·s, 0) ds, the visible cosine-weighted fraction of the sky:
//   open plane 1;  floor at the foot of an infinite wall 1/2;  centre of a well of half-angle α  sin²α;
//   inside a closed box 0.
#include "facelight/render/transfer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "facelight/render/procedural.hpp"
#include "facelight/render/sh.hpp"

namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::kPi;
using facelight::Vec3;
using facelight::Vec3f;

namespace {

const double kTwoSqrtPi = 2.0 * std::sqrt(kPi);

/// L_o under unit constant radiance of vertex `v`, baking only that vertex (pass 0).
double furnaceRadiance(const fm::Mesh& m, std::size_t v, fp::BakeSettings s,
                       fp::RayBackend backend = fp::RayBackend::Best) {
  auto baker = fp::TransferBaker::create(m, s, backend);
  EXPECT_TRUE(baker.ok()) << baker.error().message;
  (*baker)->run(0, v, v + 1);
  (*baker)->endPass(0);
  const auto t = (*baker)->result();
  return kTwoSqrtPi * t.at(v, 0)[0];
}

fp::BakeSettings settings(fp::TransferKind k, int samples = 16384, int band = 2) {
  fp::BakeSettings s;
  s.kind = k;
  s.samples = samples;
  s.maxBand = band;
  s.seed = 42;
  return s;
}

/// Â_l of max(cos, 0) (Ramamoorthi & Hanrahan 2001 eq. 8–9), written out for l <= 4 as the independent oracle.
double cosineLobe(int l) {
  switch (l) {
    case 0: return kPi;
    case 1: return 2.0 * kPi / 3.0;
    case 2: return kPi / 4.0;
    case 3: return 0.0;
    case 4: return -kPi / 24.0;
  }
  return NAN;
}

/// A small floor patch whose centre vertex (index 4) is at (x, 0, z), normal +z.
fm::Mesh floorPatch(float x, float z, float half) { return fm::groundGrid(x - half, x + half, -half, half, z, 2); }

}  // namespace

TEST(Transfer, OpenPlaneShadowedEqualsUnshadowedAndFurnaceIsOne) {
  const auto plane = fm::groundGrid(-1, 1, -1, 1, 0, 4);
  const double un = furnaceRadiance(plane, 12, settings(fp::TransferKind::Unshadowed));
  const double sh = furnaceRadiance(plane, 12, settings(fp::TransferKind::Shadowed));
  EXPECT_NEAR(un, 1.0, 2e-3);  // MC (stratified) error of the cosine integral
  EXPECT_EQ(un, sh);           // no occluder: the same samples, the same sum, bit for bit
}

TEST(Transfer, UnshadowedMatchesRotatedCosineLobe) {
  // T_lm = (1/π) Â_l Y_lm(n) for an unoccluded vertex (numerics.md §2 analytic test 1), for a tilted normal.
  fm::Mesh m = fm::groundGrid(-1, 1, -1, 1, 0, 1);
  const Vec3f n = Vec3f(0.3f, -0.5f, 0.8f).normalized();
  for (auto& nn : m.normals) nn = n;
  auto s = settings(fp::TransferKind::Unshadowed, 40000, 4);
  auto t = fp::bakeTransfer(m, s);
  ASSERT_TRUE(t.ok()) << t.error().message;
  std::vector<double> y(facelight::shCount(4));
  facelight::sh::evalBasis(n.cast<double>(), 4, y);
  for (int l = 0; l <= 4; ++l) {
    for (int mm = -l; mm <= l; ++mm) {
      const int i = facelight::shIndex(l, mm);
      EXPECT_NEAR(t->at(0, 0)[static_cast<std::size_t>(i)], cosineLobe(l) / kPi * y[static_cast<std::size_t>(i)], 2e-3)
          << "l=" << l << " m=" << mm;
    }
  }
}

TEST(Transfer, FootOfInfiniteWallSeesHalfTheSky) {
  // Floor vertex 1 mm from a wall 2 km wide and 1 km high: the blocked region is the half-space x > 0 up to
  // atan(1e-3/1e3) — the cosine-weighted visible fraction is 1/2 to ~1e-6.
  auto m = floorPatch(-1e-3f, 0, 5e-4f);
  fm::append(m, fm::wallQuad(0, -1000, 1000, 0, 1000));
  auto s = settings(fp::TransferKind::Shadowed);
  s.rayOffset = 1e-9f;  // the bounding radius is ~1 km: keep the origin offset well under the 1 mm
  EXPECT_NEAR(furnaceRadiance(m, 4, s), 0.5, 5e-3);
  EXPECT_NEAR(furnaceRadiance(m, 4, s, fp::RayBackend::BruteForce), furnaceRadiance(m, 4, s), 1e-9);
}

TEST(Transfer, BottomOfWellSeesSinSquaredAlpha) {
  // E = π sin²α at the centre of the floor of a cylindrical well, tan α = r/h (numerics.md §2).
  for (const double alpha : {0.2, 0.6, 1.1}) {
    const float r = 1.0f, h = static_cast<float>(r / std::tan(alpha));
    auto m = floorPatch(0, -h, 0.25f);
    fm::append(m, fm::cylinderTube(r, -h - 0.01f, 0, 512));
    const double lo = furnaceRadiance(m, 4, settings(fp::TransferKind::Shadowed));
    EXPECT_NEAR(lo, std::pow(std::sin(alpha), 2), 4e-3) << "alpha " << alpha;
  }
}

TEST(Transfer, InsideAClosedBoxIsDark) {
  auto m = floorPatch(0, 0.01f, 0.1f);
  auto box = fm::box(Vec3f(-1, -1, -0.5f), Vec3f(1, 1, 1));
  fm::append(m, box);
  auto s = settings(fp::TransferKind::Shadowed, 4096, 3);
  auto baker = fp::TransferBaker::create(m, s);
  ASSERT_TRUE(baker.ok());
  (*baker)->run(0, 4, 5);
  const auto t = (*baker)->result();
  for (float c : t.at(4, 0)) EXPECT_EQ(c, 0.0f);
}

TEST(Transfer, WhiteFurnaceInterreflectionIncreasesTowardsOne) {
  // ρ = 1 in a furnace of radiance 1: every direction sees either sky (1) or a wall whose exact radiance is 1, so
  // L_o → 1 as bounces → ∞, monotonically, never above 1. In a well: sin²α direct, then each bounce adds light.
  const double alpha = 0.6;
  const float r = 1.0f, h = static_cast<float>(r / std::tan(alpha));
  auto m = floorPatch(0, -h, 0.25f);
  fm::append(m, fm::cylinderTube(r, -h - 0.01f, 0, 64));
  m.albedo = Vec3f(1, 1, 1);
  double previous = std::pow(std::sin(alpha), 2) - 4e-3;
  for (int bounces : {1, 2, 4}) {
    auto s = settings(fp::TransferKind::Interreflected, 1024, 1);
    s.bounces = bounces;
    auto t = fp::bakeTransfer(m, s);
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_EQ(t->channels, 3);
    const double lo = kTwoSqrtPi * t->at(4, 0)[0];
    EXPECT_GT(lo, previous) << bounces << " bounces";
    EXPECT_LT(lo, 1.0 + 1e-2);
    for (int c = 1; c < 3; ++c) EXPECT_FLOAT_EQ(t->at(4, c)[0], t->at(4, 0)[0]);  // white: channels equal
    previous = lo;
  }
  EXPECT_GT(previous, 0.7);  // four bounces recover most of the light the walls pass on
}

TEST(Transfer, InterreflectionScalesWithAlbedoPerChannel) {
  auto m = floorPatch(0, -1.0f, 0.25f);
  fm::append(m, fm::cylinderTube(1, -1.01f, 0, 64));
  m.albedo = Vec3f(0.8f, 0.4f, 0.0f);
  auto s = settings(fp::TransferKind::Interreflected, 1024, 1);
  auto ir = fp::bakeTransfer(m, s);
  s.kind = fp::TransferKind::Shadowed;
  auto sh = fp::bakeTransfer(m, s);
  ASSERT_TRUE(ir.ok() && sh.ok());
  // Blue has albedo 0: nothing at all. Red gets more than ρ·direct (the bounce), green likewise.
  EXPECT_EQ(ir->at(4, 2)[0], 0.0f);
  EXPECT_GT(ir->at(4, 0)[0], 0.8f * sh->at(4, 0)[0]);
  EXPECT_GT(ir->at(4, 1)[0], 0.4f * sh->at(4, 0)[0]);
  // The bounce term scales with ρ² (ρ at the wall and ρ at the floor): red/green bounce ratio is 4.
  const double bounceR = ir->at(4, 0)[0] - 0.8 * sh->at(4, 0)[0];
  const double bounceG = ir->at(4, 1)[0] - 0.4 * sh->at(4, 0)[0];
  EXPECT_NEAR(bounceR / bounceG, 4.0, 1e-3);
}

TEST(Transfer, DeterministicAndIndependentOfTheSplit) {
  const auto m = fm::arch();
  auto s = settings(fp::TransferKind::Interreflected, 64, 2);
  auto a = fp::bakeTransfer(m, s);
  ASSERT_TRUE(a.ok());
  auto baker = fp::TransferBaker::create(m, s);
  ASSERT_TRUE(baker.ok());
  for (int pass = 0; pass < (*baker)->passes(); ++pass) {
    for (std::size_t first = 0; first < m.vertexCount(); first += 37) (*baker)->run(pass, first, first + 37);
    (*baker)->endPass(pass);
  }
  EXPECT_EQ((*baker)->result().coeffs, a->coeffs);
  s.seed = 43;
  auto c = fp::bakeTransfer(m, s);
  EXPECT_NE(c->coeffs, a->coeffs);
}

TEST(Transfer, RejectsBadSettings) {
  const auto m = fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  fp::BakeSettings s;
  s.maxBand = -1;
  EXPECT_FALSE(fp::TransferBaker::create(m, s).ok());
  s.maxBand = fp::kMaxTransferBand + 1;
  EXPECT_FALSE(fp::TransferBaker::create(m, s).ok());
  s = {};
  s.samples = 3;
  EXPECT_FALSE(fp::TransferBaker::create(m, s).ok());
  s = {};
  s.kind = fp::TransferKind::Interreflected;
  s.bounces = 0;
  EXPECT_FALSE(fp::TransferBaker::create(m, s).ok());
  s = {};
  s.rayOffset = NAN;
  EXPECT_FALSE(fp::TransferBaker::create(m, s).ok());
  EXPECT_FALSE(fp::transferKindFromString("glossy").ok());
  EXPECT_EQ(*fp::transferKindFromString("interreflected"), fp::TransferKind::Interreflected);
}

TEST(Transfer, HighBandAndMinimalSamplesStayFinite) {
  const auto m = fm::columnDrum();
  auto s = settings(fp::TransferKind::Shadowed, 4, fp::kMaxTransferBand);
  auto t = fp::bakeTransfer(m, s);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->samples, 4u);
  for (float c : t->coeffs) ASSERT_TRUE(std::isfinite(c));
}

TEST(Transfer, ShadeIsTheDotProductPerChannel) {
  fp::TransferSet t;
  t.maxBand = 1;
  t.channels = 1;
  t.vertexCount = 1;
  t.coeffs = {1, 2, 3, 4};
  const std::array<std::vector<double>, 3> light{std::vector<double>{1, 0, 0, 0}, std::vector<double>{0, 1, 1, 0},
                                                 std::vector<double>{1, 1, 1, 1, 9, 9, 9, 9, 9}};
  const Vec3 c = fp::shade(t, 0, light, Vec3f(1, 0.5f, 0.25f));
  EXPECT_DOUBLE_EQ(c.x(), 1.0);
  EXPECT_DOUBLE_EQ(c.y(), 0.5 * 5.0);
  EXPECT_DOUBLE_EQ(c.z(), 0.25 * 10.0);  // extra light bands beyond the transfer's are ignored
}
