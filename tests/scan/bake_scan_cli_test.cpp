// facelight-bake on scans as a user runs it: the test vessel exported by --make-test-scan, each format baked into a
// version-2 asset with its colour and the JSON report; bad input exits 1 with its message and writes nothing; the
// procedural models' version-1 assets come out byte for byte as the shipped ones.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "facelight/render/find_placement.hpp"
#include "facelight/render/prt_asset.hpp"

namespace fp = facelight::prt;
namespace fs = std::filesystem;

namespace {

const std::string kBake = FACELIGHT_BAKE_TOOL;

struct ToolRun {
  int code = -1;
  std::string text;  // stdout and stderr
};
ToolRun run(const std::string& args) {
  ToolRun r;
  const std::string cmd = kBake + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.text += buf.data();
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path dir() {
  static const fs::path d = [] {
    const fs::path x = fs::temp_directory_path() / ("facelight_bake_scan_" + std::to_string(::getpid()));
    fs::remove_all(x);
    fs::create_directories(x);
    return x;
  }();
  return d;
}

void makeScanOnce() {
  static const bool made = [] {
    const ToolRun r =
        run("--make-test-scan " + (dir() / "scan").string() + " --test-scan-triangles 6000 --test-scan-texture 256");
    EXPECT_EQ(r.code, 0) << r.text;
    return true;
  }();
  (void)made;
}

bool noTmpLeft(const fs::path& d) {
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".tmp") return false;
  return true;
}

}  // namespace

TEST(BakeScanCli, EachFormatBakesIntoAVersion2AssetWithItsColourAndAReport) {
  makeScanOnce();
  struct Case {
    const char* file;
    const char* extra;
    bool texture;
  };
  for (const Case c :
       {Case{"vessel.glb", "", true}, Case{"vessel.obj", "", true}, Case{"vessel.ply", "--up z", false}}) {
    const fs::path out = dir() / (std::string(c.file) + ".flprt");
    const fs::path report = dir() / (std::string(c.file) + ".json");
    const ToolRun r =
        run((dir() / "scan" / c.file).string() + " -o " + out.string() + " --triangles 2000 --texture 64 " +
            "--samples 64 --threads 2 --error-samples 5000 --report " + report.string() + " " + c.extra);
    ASSERT_EQ(r.code, 0) << c.file << ":\n" << r.text;
    EXPECT_NE(r.text.find("peak memory"), std::string::npos) << r.text;
    EXPECT_NE(r.text.find("Hausdorff"), std::string::npos);
    auto a = fp::readAsset(out);
    ASSERT_TRUE(a.ok()) << a.error().message;
    EXPECT_EQ(a->version, 2u);
    EXPECT_EQ(a->mesh.name, "vessel");
    EXPECT_LE(a->mesh.triangleCount(), 2000u);
    EXPECT_GE(a->mesh.triangleCount(), 1800u);
    EXPECT_EQ(a->transfer.kind, fp::TransferKind::Shadowed);
    EXPECT_EQ(a->transfer.maxBand, 3);
    if (c.texture) {
      ASSERT_FALSE(a->texture.empty()) << c.file;
      EXPECT_EQ(a->texture.levels[0].width, 64);
      EXPECT_EQ(a->texture.levels.size(), 7u);
      EXPECT_EQ(a->mesh.uvs.size(), a->mesh.vertexCount());
      EXPECT_TRUE(a->mesh.colours.empty());
    } else {
      EXPECT_TRUE(a->texture.empty());
      EXPECT_EQ(a->mesh.colours.size(), a->mesh.vertexCount());
    }
    // The model frame: base on z = 0, upright.
    const auto b = facelight::mesh::bounds(a->mesh);
    EXPECT_NEAR(b.min.z(), 0.0f, 1e-6f);
    EXPECT_NEAR(b.max.z(), 0.6f, 1e-3f) << c.file;
    std::ifstream jf(report);
    const auto j = nlohmann::json::parse(jf);
    EXPECT_GT(j.at("peak_rss_mib").get<double>(), 1.0);
    EXPECT_GT(j.at("seconds").at("total").get<double>(), 0.0);
    EXPECT_EQ(j.at("source").at("triangles").get<std::size_t>(),
              5852u);  // testScanParamsFor(6000): 38 rings, 76 segments
    EXPECT_LT(j.at("simplify").at("hausdorff_m").get<double>(), 0.005);
    EXPECT_GT(j.at("simplify").at("meshopt_error_m").get<double>(), 0.0);
    EXPECT_EQ(j.at("source").at("colour").get<std::string>(), c.texture ? "texture" : "vertex colours");
  }
  EXPECT_TRUE(noTmpLeft(dir()));
}

TEST(BakeScanCli, InterreflectedScanLeavesTheReceiverAlbedoToTheRenderer) {
  makeScanOnce();
  const fs::path out = dir() / "inter.flprt";
  const ToolRun r = run(
      (dir() / "scan" / "vessel.glb").string() + " -o " + out.string() +
      " --kind interreflected --bands 2 --triangles 1000 --texture 32 --samples 64 --threads 2 --error-samples 2000");
  ASSERT_EQ(r.code, 0) << r.text;
  auto a = fp::readAsset(out);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(a->transfer.channels, 3);
  EXPECT_FALSE(a->transfer.receiverAlbedoIncluded);
}

TEST(BakeScanCli, PlaceWritesATemplateThenChecksIt) {
  makeScanOnce();
  const fs::path out = dir() / "placed.flprt", toml = dir() / "placed.toml";
  const std::string args = (dir() / "scan" / "vessel.ply").string() + " --up z -o " + out.string() + " --place " +
                           toml.string() + " --triangles 1000 --samples 16 --threads 2 --error-samples 1000";
  ToolRun r = run(args);
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("wrote the placement template"), std::string::npos) << r.text;
  auto p = fp::readPlacement(toml);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(fs::weakly_canonical(p->asset), fs::weakly_canonical(out));
  std::ofstream(toml) << "asset = \"placed.flprt\"\n[pose]\ntranslation_m = [0, 0, -0.3]\n";
  r = run(args);
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("check: find 'vessel': reaches 0.300 m below the ground"), std::string::npos) << r.text;
  // The PLY read with the default up (y): it lies along its y, and the bake says so.
  r = run((dir() / "scan" / "vessel.ply").string() + " -o " + (dir() / "lying.flprt").string() +
          " --triangles 1000 --samples 16 --threads 2 --error-samples 1000");
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("y up assumed"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("lies along its y"), std::string::npos) << r.text;
}

TEST(BakeScanCli, BadInputExitsOneWithItsMessageAndWritesNothing) {
  const fs::path d = dir() / "bad";
  fs::create_directories(d);
  std::ofstream(d / "nan.obj") << "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
  ToolRun r = run((d / "nan.obj").string() + " -o " + (d / "nan.flprt").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.text.find("non-finite"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(d / "nan.flprt"));
  { std::ofstream(d / "huge.glb") << "x"; }
  fs::resize_file(d / "huge.glb", std::uintmax_t{2048} << 20);  // sparse
  r = run((d / "huge.glb").string() + " -o " + (d / "huge.flprt").string() + " --report " + (d / "huge.json").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.text.find("2048.0 MiB, above the limit of 1024.0 MiB"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(d / "huge.flprt"));
  EXPECT_FALSE(fs::exists(d / "huge.json"));
  fs::remove(d / "huge.glb");
  // An existing asset is left as it was when the new bake fails.
  std::ofstream(d / "keep.flprt") << "old";
  r = run((d / "nan.obj").string() + " -o " + (d / "keep.flprt").string());
  EXPECT_EQ(r.code, 1);
  std::ifstream kf(d / "keep.flprt");
  std::string kept;
  kf >> kept;
  EXPECT_EQ(kept, "old");
  EXPECT_TRUE(noTmpLeft(d));
  r = run((d / "nan.obj").string() + " -o x.flprt --unit inch");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.text.find("expected m, cm or mm"), std::string::npos);
}

TEST(BakeScanCli, ProceduralModelsStayVersion1ByteForByte) {
  const fs::path shipped = fs::path(FACELIGHT_SOURCE_DIR) / "assets" / "models" / "column_drum.flprt";
  ASSERT_TRUE(fs::exists(shipped)) << shipped;
  const fs::path out = dir() / "column_drum.flprt";
  const ToolRun r = run("column_drum --bands 3 --samples 4096 --threads 2 -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.text;
  std::ifstream a(shipped, std::ios::binary), b(out, std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string sb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  EXPECT_EQ(sa.size(), sb.size());
  EXPECT_TRUE(sa == sb) << "the regenerated column_drum.flprt differs from assets/models/";
  auto asset = fp::readAsset(shipped);
  ASSERT_TRUE(asset.ok()) << asset.error().message;
  EXPECT_EQ(asset->version, 1u);
}
