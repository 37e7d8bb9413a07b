// The scan path's pieces: the test scan, import of each format with its colour, bad input said, textures and mips,
// simplification to a budget with bounded error and closed seams, the sampled surface distance, and interreflected
// transfer without the receiver's albedo.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "facelight/render/procedural.hpp"
#include "facelight/render/scan_import.hpp"
#include "facelight/render/simplify.hpp"
#include "facelight/render/test_scan.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/transfer.hpp"

namespace fm = facelight::mesh;
namespace fs = std::filesystem;
using facelight::Vec3f;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("facelight_scan_test_" + std::to_string(::getpid())) / name;
  fs::create_directories(d);
  return d;
}

void writeText(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

bool hasNote(const fm::ScanImport& s, const std::string& part) {
  for (const auto& n : s.notes)
    if (n.find(part) != std::string::npos) return true;
  return false;
}

/// The small test scan and its three exports, made once.
struct Exported {
  fm::TestScan scan;
  fs::path dir;
};
const Exported& exported() {
  static const Exported e = [] {
    Exported x;
    fm::TestScanParams p;
    p.segments = 64;
    p.rings = 32;
    p.texturePx = 256;
    x.scan = fm::makeTestScan(p);
    x.dir = tempDir("export");
    EXPECT_TRUE(fm::exportTestScan(x.scan, x.dir).ok());
    return x;
  }();
  return e;
}

double maxDiff(const fm::Bounds& a, const fm::Bounds& b) {
  return std::max((a.min - b.min).cwiseAbs().maxCoeff(), (a.max - b.max).cwiseAbs().maxCoeff());
}

}  // namespace

TEST(TestScan, IsDeterministicValidOpenAtTheMouthAndManifold) {
  const auto a = fm::makeTestScan(), b = fm::makeTestScan();
  ASSERT_TRUE(fm::validate(a.mesh).ok()) << fm::validate(a.mesh).error().message;
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.texture.rgb, b.texture.rgb);
  const fm::TestScanParams p;
  EXPECT_EQ(a.mesh.triangleCount(), static_cast<std::size_t>(2 * p.segments * p.rings + p.segments));
  const auto e = fm::countEdges(a.mesh);
  EXPECT_EQ(e.border, static_cast<std::size_t>(p.segments));  // the mouth
  EXPECT_EQ(e.nonManifold, 0u);
  const auto bb = fm::bounds(a.mesh);
  EXPECT_NEAR(bb.min.z(), 0.0f, 1e-6f);
  EXPECT_NEAR(bb.max.z(), p.height, 1e-6f);
  EXPECT_EQ(fm::testScanParamsFor(1000000).segments, 1000);
}

TEST(ScanImport, GlbAndObjKeepTheTextureAtTheirUvs) {
  const auto& e = exported();
  for (const char* file : {"vessel.glb", "vessel.obj"}) {
    auto s = fm::importScan(e.dir / file);
    ASSERT_TRUE(s.ok()) << file << ": " << s.error().message;
    EXPECT_EQ(s->colour, fm::ColourSource::Texture) << file;
    EXPECT_EQ(s->texture.width, 256);
    EXPECT_EQ(s->texture.rgb, e.scan.texture.rgb) << file << ": the texture's texels, row 0 = v = 0";
    EXPECT_EQ(s->mesh.triangleCount(), e.scan.mesh.triangleCount()) << file;
    EXPECT_LT(maxDiff(fm::bounds(s->mesh), fm::bounds(e.scan.mesh)), 1e-5) << file << ": y up turned to z up";
    EXPECT_FALSE(s->normalsComputed);
    EXPECT_EQ(s->degenerateDropped, 0u);
    // The colour at a vertex through its imported uv is the generator's (found by position and uv).
    std::size_t matched = 0;
    for (std::size_t i = 0; i < e.scan.mesh.vertexCount(); i += 97) {
      for (std::size_t j = 0; j < s->mesh.vertexCount(); ++j) {
        if ((s->mesh.positions[j] - e.scan.mesh.positions[i]).norm() < 1e-5f &&
            (s->mesh.uvs[j] - e.scan.mesh.uvs[i]).norm() < 1e-5f) {
          EXPECT_LT((fm::sampleLinear(s->texture, s->mesh.uvs[j]) - e.scan.mesh.colours[i]).cwiseAbs().maxCoeff(),
                    1e-4f);
          ++matched;
          break;
        }
      }
    }
    EXPECT_GT(matched, 10u) << file;
  }
}

TEST(ScanImport, PlyKeepsItsVertexColoursInLinearLight) {
  const auto& e = exported();
  fm::ScanImportOptions o;
  o.up = fm::UpAxis::Z;
  auto s = fm::importScan(e.dir / "vessel.ply", o);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->colour, fm::ColourSource::VertexColours);
  ASSERT_EQ(s->mesh.colours.size(), s->mesh.vertexCount());
  EXPECT_TRUE(s->mesh.uvs.empty());
  EXPECT_LT(maxDiff(fm::bounds(s->mesh), fm::bounds(e.scan.mesh)), 1e-5);
  // PLY's 8-bit sRGB colours decoded: within a quantisation step of the generator's linear colours.
  std::size_t matched = 0;
  for (std::size_t i = 0; i < e.scan.mesh.vertexCount(); i += 53) {
    for (std::size_t j = 0; j < s->mesh.vertexCount(); ++j) {
      if ((s->mesh.positions[j] - e.scan.mesh.positions[i]).norm() < 1e-6f &&
          (s->mesh.colours[j] - e.scan.mesh.colours[i]).cwiseAbs().maxCoeff() < 0.01f) {
        ++matched;
        break;
      }
    }
  }
  EXPECT_GT(matched, 15u);
  // Read with the default up (y for a PLY, said), it lies on its side: height along y.
  auto lying = fm::importScan(e.dir / "vessel.ply");
  ASSERT_TRUE(lying.ok());
  EXPECT_TRUE(hasNote(*lying, "--up z"));
  const auto b = fm::bounds(lying->mesh);
  EXPECT_NEAR(b.max.y() - b.min.y(), 0.6f, 1e-4f);
}

TEST(ScanImport, UnitScalesAndIsSaidForGltf) {
  const auto& e = exported();
  fm::ScanImportOptions o;
  o.unit = fm::Unit::Millimetre;
  o.unitGiven = true;
  auto obj = fm::importScan(e.dir / "vessel.obj", o);
  ASSERT_TRUE(obj.ok());
  const auto b = fm::bounds(obj->mesh);
  EXPECT_NEAR(b.max.z() - b.min.z(), 0.0006f, 1e-7f);
  auto glb = fm::importScan(e.dir / "vessel.glb", o);
  ASSERT_TRUE(glb.ok());
  EXPECT_TRUE(hasNote(*glb, "glTF is in metres"));
  EXPECT_FALSE(fm::unitFromString("inch").ok());
  EXPECT_FALSE(fm::upAxisFromString("x").ok());
}

// ---- bad input ------------------------------------------------------------------------------------------------

TEST(ScanBadInput, NoNormalsAreComputedAndSaid) {
  const auto d = tempDir("nonormals");
  writeText(d / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  auto s = fm::importScan(d / "t.obj");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_TRUE(s->normalsComputed);
  EXPECT_TRUE(hasNote(*s, "no normals: computed"));
  EXPECT_TRUE(fm::validate(s->mesh).ok());
  // No UVs and no colours: the uniform albedo, said.
  EXPECT_EQ(s->colour, fm::ColourSource::Uniform);
  EXPECT_TRUE(hasNote(*s, "uniform albedo"));
}

TEST(ScanBadInput, DegenerateTrianglesAreDroppedAndCounted) {
  const auto d = tempDir("degenerate");
  // A tetrahedron, a zero-area (collinear) triangle and one with a repeated corner.
  writeText(d / "t.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 2 0 0\n"
            "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2 5\nf 1 1 3\n");
  auto s = fm::importScan(d / "t.obj");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->degenerateDropped, 2u);
  EXPECT_EQ(s->mesh.triangleCount(), 4u);
  EXPECT_EQ(s->mesh.vertexCount(), 4u) << "the vertex only the dropped triangles used is gone";
  EXPECT_TRUE(hasNote(*s, "2 degenerate triangle(s)"));
}

TEST(ScanBadInput, NonManifoldEdgesAreCounted) {
  const auto d = tempDir("nonmanifold");
  // Three triangles on the edge 1-2.
  writeText(d / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  auto s = fm::importScan(d / "t.obj");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->nonManifoldEdges, 1u);
  EXPECT_TRUE(hasNote(*s, "1 non-manifold edge(s)"));
}

TEST(ScanBadInput, NanPositionsAreRefusedWithTheirCount) {
  const auto d = tempDir("nan");
  writeText(d / "t.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\nnan 0 0\n0 1 0\n0 nan 1\n3 0 1 2\n3 0 2 3\n");
  auto s = fm::importScan(d / "t.ply");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("2 of 4 vertices have non-finite"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("t.ply"), std::string::npos);
}

TEST(ScanBadInput, AMissingTextureIsNamedAndTheUniformAlbedoUsed) {
  const auto d = tempDir("missingtex");
  writeText(d / "t.mtl", "newmtl m\nKd 0.5 0.4 0.3\nmap_Kd photos/missing_texture.jpg\n");
  writeText(d / "t.obj",
            "mtllib t.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
            "f 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/1\n");
  auto s = fm::importScan(d / "t.obj");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->colour, fm::ColourSource::Uniform);
  EXPECT_TRUE(hasNote(*s, "missing_texture.jpg")) << (s->notes.empty() ? "" : s->notes[0]);
  EXPECT_TRUE(hasNote(*s, "missing"));
  EXPECT_NEAR(s->mesh.albedo.x(), 0.5f, 1e-6f);
}

TEST(ScanBadInput, AFileAboveTheLimitIsRefusedBeforeReading) {
  const auto d = tempDir("big");
  const fs::path big = d / "huge.glb";
  { std::ofstream(big) << "x"; }
  fs::resize_file(big, std::uintmax_t{2048} << 20);  // sparse: 2 GiB of nothing, no disk used
  auto s = fm::importScan(big);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("2048.0 MiB"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("--max-file-mib"), std::string::npos);
  EXPECT_NE(s.error().message.find("before reading"), std::string::npos);
  fs::remove(big);
  auto missing = fm::importScan(d / "nope.obj");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such file"), std::string::npos);
}

// ---- textures -------------------------------------------------------------------------------------------------

TEST(Texture, SrgbRoundTripAndLinearLightDownsizing) {
  for (int i = 0; i < 256; ++i) {
    const float l = fm::srgb8ToLinear(static_cast<std::uint8_t>(i));
    EXPECT_EQ(std::lround(fm::linearToSrgb(l) * 255.0f), i);
  }
  // A 0/255 checkerboard averages to half the light: sRGB 188, not 128.
  fm::TextureImage t;
  t.width = t.height = 64;
  t.rgb.resize(64 * 64 * 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) t.rgb[static_cast<std::size_t>((y * 64 + x) * 3 + c)] = ((x + y) % 2) != 0 ? 255 : 0;
  const auto small = fm::downsize(t, 16);
  EXPECT_EQ(small.width, 16);
  for (auto v : small.rgb) EXPECT_EQ(v, 188);
  EXPECT_EQ(fm::downsize(t, 100).rgb, t.rgb) << "never enlarged";
}

TEST(Texture, MipChainHalvesToOneTexel) {
  fm::TextureImage t;
  t.width = 300;
  t.height = 200;
  t.rgb.assign(300 * 200 * 3, 90);
  const auto mips = fm::buildMips(t);
  ASSERT_TRUE(fm::validate(mips).ok()) << fm::validate(mips).error().message;
  ASSERT_EQ(mips.levels.size(), 9u);  // 300 150 75 37 18 9 4 2 1
  EXPECT_EQ(mips.levels[3].width, 37);
  EXPECT_EQ(mips.levels[3].height, 25);
  EXPECT_EQ(mips.levels.back().width, 1);
  EXPECT_EQ(mips.levels.back().height, 1);
  EXPECT_EQ(mips.levels.back().rgb[0], 90) << "a flat colour stays itself";
  auto bad = mips;
  bad.levels[2].width = 70;
  EXPECT_FALSE(fm::validate(bad).ok());
}

// ---- simplification -------------------------------------------------------------------------------------------

TEST(Simplify, HitsTheBudgetWithBoundedErrorAndKeepsSeamsAndTheMouthClosed) {
  const auto s = fm::makeTestScan();  // 9312 triangles, 0.6 m
  for (std::size_t budget : {4000u, 1500u}) {
    fm::SimplifyOptions o;
    o.targetTriangles = budget;
    auto r = fm::simplify(s.mesh, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const auto& m = r->mesh;
    ASSERT_TRUE(fm::validate(m).ok());
    EXPECT_TRUE(r->reachedTarget);
    EXPECT_LE(m.triangleCount(), budget);
    EXPECT_GE(m.triangleCount(), budget * 9 / 10);
    EXPECT_EQ(m.uvs.size(), m.vertexCount());
    EXPECT_EQ(m.colours.size(), m.vertexCount());
    // The UV seam down the side stays a seam: no triangle spans it (u from ~0 to ~1).
    for (std::size_t t = 0; t < m.indices.size(); t += 3) {
      float lo = 2, hi = -1;
      for (int k = 0; k < 3; ++k) {
        lo = std::min(lo, m.uvs[m.indices[t + static_cast<std::size_t>(k)]].x());
        hi = std::max(hi, m.uvs[m.indices[t + static_cast<std::size_t>(k)]].x());
      }
      ASSERT_LT(hi - lo, 0.5f) << "triangle " << t / 3 << " spans the UV seam";
    }
    // No crack: the welded mesh has the same open border (the mouth, locked) and nothing else.
    const auto e = fm::countEdges(m);
    EXPECT_EQ(e.border, fm::countEdges(s.mesh).border);
    EXPECT_EQ(e.nonManifold, 0u);
    // The error: meshoptimizer's estimate and the sampled distance, both small against the 0.6 m vessel.
    const auto h = fm::hausdorff(s.mesh, m, 20000);
    EXPECT_LT(h.hausdorff(), 0.004) << budget;
    EXPECT_LT(h.sourceToResult.mean, 0.001);
    EXPECT_GT(r->errorMetres, 0.0);
    EXPECT_LT(r->errorMetres, 0.004);
  }
  fm::SimplifyOptions o;
  o.targetTriangles = 100000;
  auto same = fm::simplify(s.mesh, o);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->mesh.triangleCount(), s.mesh.triangleCount());
  o.targetTriangles = 0;
  EXPECT_FALSE(fm::simplify(s.mesh, o).ok());
}

TEST(SurfaceDistance, IsZeroToItselfAndTheOffsetToAShiftedCopy) {
  const auto a = fm::groundGrid(-1, 1, -1, 1, 0, 20);
  auto b = a;
  for (auto& p : b.positions) p.z() += 0.001f;
  const auto self = fm::sampledDistance(a, a, 2000);
  EXPECT_LT(self.max, 1e-6);
  const auto off = fm::sampledDistance(a, b, 2000);
  EXPECT_NEAR(off.mean, 0.001, 1e-6);
  EXPECT_NEAR(off.max, 0.001, 1e-6);
  const Vec3f q = fm::closestPointOnTriangle(Vec3f(2, 2, 1), Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
  EXPECT_NEAR(q.x(), 0.5f, 1e-6f);
  EXPECT_NEAR(q.y(), 0.5f, 1e-6f);
  EXPECT_NEAR(q.z(), 0.0f, 1e-6f);
}

// ---- interreflection without the receiver's albedo -------------------------------------------------------------

TEST(ScanTransfer, ExcludingTheReceiverAlbedoIsTheSameTransferDividedByIt) {
  facelight::prt::BakeSettings s;
  s.kind = facelight::prt::TransferKind::Interreflected;
  s.maxBand = 2;
  s.samples = 256;
  fm::Mesh m = fm::wallStretch();
  m.albedo = Vec3f(0.5f, 0.25f, 0.8f);
  auto with = facelight::prt::bakeTransfer(m, s);
  s.excludeReceiverAlbedo = true;
  auto without = facelight::prt::bakeTransfer(m, s);
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_TRUE(with->receiverAlbedoIncluded);
  EXPECT_FALSE(without->receiverAlbedoIncluded);
  for (std::size_t v = 0; v < m.vertexCount(); v += 7) {
    for (int c = 0; c < 3; ++c) {
      const auto a = with->at(v, c), b = without->at(v, c);
      for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], m.albedo[c] * b[i], 1e-5f);
    }
  }
  // Per-vertex albedo for the bounces: the wrong count is refused.
  s.vertexAlbedo.assign(3, Vec3f(0.5f, 0.5f, 0.5f));
  EXPECT_FALSE(facelight::prt::bakeTransfer(m, s).ok());
}
