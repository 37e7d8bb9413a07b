// `facelight-renderdemo --scan-sweep DIR --scan-sweep-size smoke` as a user runs it (a scanned find's budget,
// triangles x bands x texture, error against CPU per frame): scan_budget.csv has the report's leading columns,
// exactly one default row and one reference row whose error is 0, every budget's error finite and above 0 (a
// simplified mesh is not the source), at least one row on the Pareto front, and fewer triangles draw further from
// the reference than more at the same bands and texture. No timing is asserted (llvmpipe on a shared machine).
// Skips, saying why, where no surfaceless GLES 3 context can be made.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "../prt/sweep_csv.hpp"
#include "facelight/render/output.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kRenderDemo = FACELIGHT_RENDERDEMO_TOOL;

}  // namespace

TEST(ScanBudgetSweep, SmokeCsvHasOneDefaultAZeroReferenceAndFewerTrianglesCostError) {
  {
    auto probe = facelight::output::SurfacelessOutput::create({8, 8, std::nullopt, false});
    if (!probe) GTEST_SKIP() << "no surfaceless GLES 3 context: " << probe.error().message;
  }
  const fs::path dir = fs::temp_directory_path() / ("fl-scan-sweep-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = kRenderDemo + " --scan-sweep " + dir.string() + " --scan-sweep-size smoke > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto csv = facelight::testing::readSweepCsv(dir / "scan_budget.csv");
  const auto& leading = facelight::testing::sweepLeadingColumns();
  ASSERT_GE(csv.header.size(), leading.size());
  EXPECT_EQ(std::vector<std::string>(csv.header.begin(), csv.header.begin() + 5), leading);
  int defaults = 0, references = 0, pareto = 0;
  std::map<std::string, double> error;  // by "bands texture triangles"
  for (const auto& row : csv.rows) {
    const std::string& name = row.at("setting");
    const double e = std::stod(row.at("error"));
    EXPECT_TRUE(std::isfinite(e) && e >= 0) << name;
    EXPECT_TRUE(std::isfinite(std::stod(row.at("cpu_ms")))) << name;
    EXPECT_EQ(row.at("error_unit"), "8-bit sRGB RMS");
    defaults += row.at("is_default") == "1";
    pareto += row.at("pareto") == "1";
    if (row.at("is_reference") == "1") {
      ++references;
      EXPECT_EQ(e, 0.0);
      continue;
    }
    EXPECT_GT(e, 0.0) << name;
    error[row.at("bands") + " " + row.at("texture") + " " + row.at("triangles")] = e;
  }
  EXPECT_EQ(defaults, 1);
  EXPECT_EQ(references, 1);
  EXPECT_GE(pareto, 1);
  ASSERT_EQ(error.size(), 8u);  // 2 budgets x 2 bands x 2 textures
  // The smoke's budgets are 2000 and 8000 triangles (simplified: at most that many).
  for (const std::string bt : {"2 128", "2 512", "3 128", "3 512"}) {
    const auto lo = std::find_if(error.begin(), error.end(), [&](const auto& kv) {
      return kv.first.starts_with(bt + " ") && std::stoul(kv.first.substr(bt.size() + 1)) <= 2000;
    });
    const auto hi = std::find_if(error.begin(), error.end(), [&](const auto& kv) {
      return kv.first.starts_with(bt + " ") && std::stoul(kv.first.substr(bt.size() + 1)) > 2000;
    });
    ASSERT_TRUE(lo != error.end() && hi != error.end()) << bt;
    EXPECT_GT(lo->second, hi->second) << bt;
  }
  EXPECT_TRUE(fs::exists(dir / "scan_budget.md"));
  fs::remove_all(dir);
}
