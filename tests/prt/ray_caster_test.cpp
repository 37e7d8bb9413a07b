// render/prt ray casting: Embree and the brute-force Möller–Trumbore caster agree ray by ray.
#include "facelight/render/ray_caster.hpp"

#include <gtest/gtest.h>

#include <random>

#include "facelight/render/procedural.hpp"

namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::Vec3f;

TEST(RayCaster, BruteForceHitsAKnownTriangle) {
  const auto wall = fm::wallQuad(1.0f, -1, 1, 0, 2);
  auto c = fp::makeRayCaster(wall, fp::RayBackend::BruteForce);
  ASSERT_TRUE(c.ok());
  const fp::Ray towards{Vec3f(0, 0, 1), Vec3f(1, 0, 0)};
  ASSERT_TRUE((*c)->occluded(towards));
  const auto h = (*c)->intersect(towards);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->t, 1.0f, 1e-6f);
  EXPECT_TRUE(h->frontFace);  // the wall's normal is −x, facing the origin
  EXPECT_FALSE((*c)->occluded(fp::Ray{Vec3f(0, 0, 1), Vec3f(-1, 0, 0)}));
  EXPECT_FALSE((*c)->occluded(fp::Ray{Vec3f(0, 0, 1), Vec3f(1, 0, 0), 0.0f, 0.5f}));  // tFar before the wall
  const auto back = (*c)->intersect(fp::Ray{Vec3f(2, 0, 1), Vec3f(-1, 0, 0)});
  ASSERT_TRUE(back.has_value());
  EXPECT_FALSE(back->frontFace);
}

TEST(RayCaster, EmbreeAgreesWithBruteForce) {
  if (!fp::embreeAvailable())
    GTEST_SKIP() << "this build has no Embree backend (FACELIGHT_WITH_EMBREE / libembree-dev)";
  const auto m = fm::arch();
  auto e = fp::makeRayCaster(m, fp::RayBackend::Embree);
  auto b = fp::makeRayCaster(m, fp::RayBackend::BruteForce);
  ASSERT_TRUE(e.ok()) << e.error().message;
  ASSERT_TRUE(b.ok());
  EXPECT_EQ((*e)->backend(), "embree");
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const auto bb = fm::bounds(m);
  int hits = 0, disagreements = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f o = bb.centre() + 1.5f * bb.radius() * Vec3f(u(rng), u(rng), u(rng));
    // Aim at a random vertex, with some scatter, so that most rays hit.
    const Vec3f& target = m.positions[static_cast<std::size_t>(rng() % m.positions.size())];
    Vec3f d = (target - o).normalized() + 0.1f * Vec3f(u(rng), u(rng), u(rng));
    if (d.norm() < 1e-3f) continue;
    d.normalize();
    const fp::Ray r{o, d};
    const auto he = (*e)->intersect(r);
    const auto hb = (*b)->intersect(r);
    EXPECT_EQ((*e)->occluded(r), he.has_value());
    if (he.has_value() != hb.has_value()) {
      ++disagreements;  // grazing an edge: allowed very rarely
      continue;
    }
    if (!he) continue;
    ++hits;
    EXPECT_NEAR(he->t, hb->t, 1e-4f * (1.0f + hb->t));
    if (he->triangle == hb->triangle) {
      EXPECT_NEAR(he->u, hb->u, 1e-3f);
      EXPECT_NEAR(he->v, hb->v, 1e-3f);
      EXPECT_EQ(he->frontFace, hb->frontFace);
    }
  }
  EXPECT_GT(hits, 1500);
  EXPECT_LE(disagreements, 3);
}

TEST(RayCaster, RejectsInvalidMesh) {
  fm::Mesh empty;
  auto c = fp::makeRayCaster(empty);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("no triangles"), std::string::npos);
}
