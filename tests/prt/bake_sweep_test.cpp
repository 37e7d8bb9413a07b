// `facelight-bake report --sweep-only` as a user runs it, at a smoke size: prt_bake_sweep.csv has the report's
// leading columns, one default row (the daemon's bake, added even when the lists leave it out), finite errors, and
// more directions at the same band lower the error (16 stratified directions against 256: a wide margin, not noise).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sweep_csv.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kBake = FACELIGHT_BAKE_TOOL;

}  // namespace

TEST(BakeSweep, SmokeCsvHasTheReportColumnsOneDefaultAndMoreSamplesLowerTheError) {
  const fs::path dir = fs::temp_directory_path() / ("fl-bake-sweep-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = kBake + " report --sweep-only --model arch --sweep-bands 1,2 --sweep-samples 16,256 " +
                          "--sweep-reference-samples 4096 --sweep-repeats 1 --out-dir " + dir.string() +
                          " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto csv = facelight::testing::readSweepCsv(dir / "prt_bake_sweep.csv");
  const auto& leading = facelight::testing::sweepLeadingColumns();
  ASSERT_GE(csv.header.size(), leading.size());
  EXPECT_EQ(std::vector<std::string>(csv.header.begin(), csv.header.begin() + 5), leading);
  ASSERT_EQ(csv.rows.size(), 5u);  // 2 bands x 2 sample counts + the daemon's L=3 samples=256
  int defaults = 0;
  std::map<std::pair<int, int>, double> error;  // (band, samples)
  for (const auto& r : csv.rows) {
    const double e = std::stod(r.at("error")), ms = std::stod(r.at("cpu_ms"));
    EXPECT_TRUE(std::isfinite(e) && e > 0) << r.at("setting");
    EXPECT_TRUE(std::isfinite(ms) && ms >= 0) << r.at("setting");
    EXPECT_EQ(r.at("error_unit"), "rel RMS");
    const int band = std::stoi(r.at("bands")), samples = std::stoi(r.at("samples"));
    EXPECT_EQ(r.at("setting"), "L=" + std::to_string(band) + " samples=" + std::to_string(samples));
    if (r.at("is_default") == "1") {
      ++defaults;
      EXPECT_EQ(r.at("setting"), "L=3 samples=256");
    } else {
      EXPECT_EQ(r.at("is_default"), "0");
    }
    error[{band, samples}] = e;
  }
  EXPECT_EQ(defaults, 1);
  for (int band : {1, 2}) {
    ASSERT_TRUE(error.contains(std::pair{band, 16}) && error.contains(std::pair{band, 256}));
    const double fine = error.at(std::pair{band, 256}), coarse = error.at(std::pair{band, 16});
    EXPECT_LT(fine, coarse) << "band " << band;
  }
  // The truncation: band 1 (4 coefficients) misses more of the sky than band 3 at the same directions.
  EXPECT_GT(error.at(std::pair{1, 256}), error.at(std::pair{3, 256}));
  EXPECT_TRUE(fs::exists(dir / "prt_bake_sweep.md"));
  EXPECT_FALSE(fs::exists(dir / "prt_order_report.csv"));  // --sweep-only
  fs::remove_all(dir);
}
