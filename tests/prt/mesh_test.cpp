// render/mesh: procedural models (the grey card too) are closed, outward-facing, deterministic; import reads OBJ, PLY
// and glTF.
#include "facelight/render/mesh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "facelight/render/mesh_import.hpp"
#include "facelight/render/procedural.hpp"

namespace fm = facelight::mesh;
using facelight::Vec3f;

namespace {

/// Signed volume by the divergence theorem: Σ a·(b×c)/6 (positive for a closed mesh with outward winding).
double signedVolume(const fm::Mesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Eigen::Vector3d a = m.positions[m.indices[t]].cast<double>();
    const Eigen::Vector3d b = m.positions[m.indices[t + 1]].cast<double>();
    const Eigen::Vector3d c = m.positions[m.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

/// Every vertex normal agrees with the winding of the triangles that use it.
void expectNormalsMatchWinding(const fm::Mesh& m) {
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Vec3f& a = m.positions[m.indices[t]];
    const Vec3f fn = (m.positions[m.indices[t + 1]] - a).cross(m.positions[m.indices[t + 2]] - a);
    if (fn.norm() < 1e-12f) continue;
    for (int k = 0; k < 3; ++k) ASSERT_GT(fn.dot(m.normals[m.indices[t + k]]), 0.0f) << m.name << " triangle " << t / 3;
  }
}

std::filesystem::path tempDir() {
  auto d = std::filesystem::temp_directory_path() / ("facelight_mesh_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST(Mesh, BoxVolumeAndWinding) {
  const auto b = fm::box(Vec3f(0, 0, 0), Vec3f(1, 2, 3));
  ASSERT_TRUE(fm::validate(b).ok());
  EXPECT_NEAR(signedVolume(b), 6.0, 1e-5);
  expectNormalsMatchWinding(b);
}

TEST(Mesh, SiteModelsAreClosedAndOutward) {
  fm::ColumnDrumParams dp;
  const auto drum = fm::columnDrum(dp);
  ASSERT_TRUE(fm::validate(drum).ok()) << fm::validate(drum).error().message;
  // Between the cylinder through the flute bottoms and the one through the ridges.
  const double rMin = dp.radius - dp.fluteDepth;
  EXPECT_GT(signedVolume(drum), facelight::kPi * rMin * rMin * dp.height);
  EXPECT_LT(signedVolume(drum), facelight::kPi * dp.radius * dp.radius * dp.height);
  expectNormalsMatchWinding(drum);

  fm::ArchParams ap;
  const auto a = fm::arch(ap);
  ASSERT_TRUE(fm::validate(a).ok()) << fm::validate(a).error().message;
  const double piers = 2.0 * ap.pierWidth * ap.pierHeight * ap.depth;
  const double rIn = ap.span / 2, rOut = rIn + ap.ringThickness;
  const double ring = 0.5 * facelight::kPi * (rOut * rOut - rIn * rIn) * ap.depth;  // joints and chords: a few %
  EXPECT_NEAR(signedVolume(a), piers + ring, 0.05 * (piers + ring));
  expectNormalsMatchWinding(a);

  fm::WallParams wp;
  const auto w = fm::wallStretch(wp);
  ASSERT_TRUE(fm::validate(w).ok()) << fm::validate(w).error().message;
  const double full = wp.length * wp.height * wp.thickness;
  EXPECT_GT(signedVolume(w), 0.4 * full);  // the ruined top takes part of it
  EXPECT_LT(signedVolume(w), full);
  expectNormalsMatchWinding(w);
  const auto b = fm::bounds(w);
  EXPECT_GE(b.min.z(), -1e-6f);
}

// The grey card: a closed thin box of the size and thickness asked, base on z = 0, its top a grid of upward normals
// covering the square exactly, its albedo the one asked (clamped to [0, 1]).
TEST(Mesh, GreyCardIsAThinBoxOnTheGround) {
  const auto c = fm::greyCard(0.2f);
  ASSERT_TRUE(fm::validate(c).ok()) << fm::validate(c).error().message;
  EXPECT_EQ(c.name, "grey_card");
  EXPECT_NEAR(signedVolume(c), 0.2 * 0.2 * 0.004, 1e-9);
  expectNormalsMatchWinding(c);
  const auto b = fm::bounds(c);
  EXPECT_FLOAT_EQ(b.min.z(), 0.0f);
  EXPECT_FLOAT_EQ(b.max.z(), 0.004f);
  EXPECT_FLOAT_EQ(b.min.x(), -0.1f);
  EXPECT_FLOAT_EQ(b.max.x(), 0.1f);
  EXPECT_FLOAT_EQ(b.min.y(), -0.1f);
  EXPECT_FLOAT_EQ(b.max.y(), 0.1f);
  EXPECT_EQ(c.albedo, Vec3f::Constant(0.18f));
  // The top (z = thickness, normal +z): 5 x 5 vertices whose triangles cover the 0.2-m square once.
  int topVertices = 0;
  for (std::size_t i = 0; i < c.positions.size(); ++i)
    if (c.normals[i].z() > 0.999f) {
      ++topVertices;
      EXPECT_FLOAT_EQ(c.positions[i].z(), 0.004f);
    }
  EXPECT_EQ(topVertices, 25);
  double topArea = 0;
  for (std::size_t t = 0; t < c.indices.size(); t += 3) {
    const Vec3f& a = c.positions[c.indices[t]];
    const Vec3f n = (c.positions[c.indices[t + 1]] - a).cross(c.positions[c.indices[t + 2]] - a);
    if (n.z() > 0) topArea += 0.5 * n.z();
  }
  EXPECT_NEAR(topArea, 0.04, 1e-8);
  const auto thick = fm::greyCard(0.5f, 0.02f, 0.5f);
  EXPECT_NEAR(signedVolume(thick), 0.5 * 0.5 * 0.02, 1e-7);
  EXPECT_EQ(thick.albedo, Vec3f::Constant(0.5f));
  EXPECT_EQ(fm::greyCard(0.2f, 0.004f, 2.0f).albedo, Vec3f::Constant(1.0f));
  EXPECT_TRUE(fm::validate(fm::greyCard(0.0f)).ok());
}

TEST(Mesh, WallIsDeterministicPerSeed) {
  fm::WallParams p;
  EXPECT_EQ(fm::fingerprint(fm::wallStretch(p)), fm::fingerprint(fm::wallStretch(p)));
  fm::WallParams q = p;
  q.seed = 2;
  EXPECT_NE(fm::fingerprint(fm::wallStretch(p)), fm::fingerprint(fm::wallStretch(q)));
}

TEST(Mesh, ValidateRejectsBadMeshes) {
  auto good = fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  auto m = good;
  m.indices.push_back(0);
  EXPECT_FALSE(fm::validate(m).ok());
  m = good;
  m.indices[5] = 1000;
  EXPECT_NE(fm::validate(m).error().message.find("out of range"), std::string::npos);
  m = good;
  m.normals[0] = Vec3f(0, 0, 2);
  EXPECT_FALSE(fm::validate(m).ok());
  m = good;
  m.positions[3].x() = std::nanf("");
  EXPECT_FALSE(fm::validate(m).ok());
  m = good;
  m.albedo = Vec3f(1.5f, 0, 0);
  EXPECT_FALSE(fm::validate(m).ok());
  m = good;
  m.indices.clear();
  EXPECT_FALSE(fm::validate(m).ok());
  m = good;
  m.normals.pop_back();
  EXPECT_FALSE(fm::validate(m).ok());
}

TEST(MeshImport, ObjRoundTrip) {
  const auto arch = fm::arch();
  const auto path = tempDir() / "arch.obj";
  ASSERT_TRUE(fm::writeObj(arch, path).ok());
  auto back = fm::importMesh(path, /*upAxisY=*/false);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->triangleCount(), arch.triangleCount());
  EXPECT_NEAR(signedVolume(*back), signedVolume(arch), 1e-3 * signedVolume(arch));
  const auto b0 = fm::bounds(arch), b1 = fm::bounds(*back);
  EXPECT_LT((b0.min - b1.min).norm(), 1e-4f);
  EXPECT_LT((b0.max - b1.max).norm(), 1e-4f);
}

TEST(MeshImport, PlyAndGltfWithUpAxisConversion) {
  const auto dir = tempDir();
  // One triangle in the y-up x–y plane... as PLY (ASCII) and as glTF 2.0 with an embedded base64 buffer.
  {
    std::ofstream f(dir / "tri.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  }
  auto ply = fm::importMesh(dir / "tri.ply", /*upAxisY=*/true);
  ASSERT_TRUE(ply.ok()) << ply.error().message;
  ASSERT_EQ(ply->triangleCount(), 1u);
  // y-up (0,1,0) becomes z-up (0,0,1); the generated normal +z(y-up) becomes −y.
  bool foundTop = false;
  for (const auto& p : ply->positions) foundTop |= (p - Vec3f(0, 0, 1)).norm() < 1e-6f;
  EXPECT_TRUE(foundTop);
  EXPECT_NEAR(ply->normals[0].y(), -1.0f, 1e-5f);

  {
    // positions (0,0,0) (1,0,0) (0,1,0) as 36 bytes of float32, indices 0 1 2 as uint16 + 2 bytes padding.
    std::ofstream f(dir / "tri.gltf");
    f << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
         R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)"
         R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)"
         R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
  }
  auto gltf = fm::importMesh(dir / "tri.gltf", true);
  ASSERT_TRUE(gltf.ok()) << gltf.error().message;
  EXPECT_EQ(gltf->triangleCount(), 1u);
  EXPECT_TRUE(fm::validate(*gltf).ok());
}

TEST(MeshImport, ErrorsNameTheFile) {
  auto missing = fm::importMesh("/nonexistent/model.obj");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/model.obj"), std::string::npos);
  const auto bad = tempDir() / "garbage.ply";
  {
    std::ofstream f(bad);
    f << "ply\nthis is not a ply header\n";
  }
  auto r = fm::importMesh(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("garbage.ply"), std::string::npos);
}
