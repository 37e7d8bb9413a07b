// `facelight-renderdemo --sweep DIR --sweep-size smoke` as a user runs it (the back path's render, error against CPU
// per frame): back_render.csv has the report's leading columns, exactly one default row (the daemon's settings), a
// reference row whose own error is 0, finite errors, and the properties that can fail: leaving out the shadow pass
// (the find's shadow on the ground and on itself) or the sky's bands above 0 draws further from the reference than
// the daemon's default does. No timing is asserted (llvmpipe on a shared machine). Skips, saying why, where no
// surfaceless GLES 3 context can be made (as tonemap_gles_test).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "../prt/sweep_csv.hpp"
#include "facelight/render/output.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kRenderDemo = FACELIGHT_RENDERDEMO_TOOL;

}  // namespace

TEST(BackRenderSweep, SmokeCsvHasOneDefaultAZeroReferenceAndTheShadowsMatter) {
  {
    auto probe = facelight::output::SurfacelessOutput::create({8, 8, std::nullopt, false});
    if (!probe) GTEST_SKIP() << "no surfaceless GLES 3 context: " << probe.error().message;
  }
  const fs::path dir = fs::temp_directory_path() / ("fl-back-sweep-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = kRenderDemo + " --sweep " + dir.string() + " --sweep-size smoke > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto csv = facelight::testing::readSweepCsv(dir / "back_render.csv");
  const auto& leading = facelight::testing::sweepLeadingColumns();
  ASSERT_GE(csv.header.size(), leading.size());
  EXPECT_EQ(std::vector<std::string>(csv.header.begin(), csv.header.begin() + 5), leading);
  std::map<std::string, std::map<std::string, std::string>> rows;  // by setting
  std::string defaultSetting, referenceSetting;
  int defaults = 0, references = 0;
  for (const auto& row : csv.rows) {
    const std::string& name = row.at("setting");
    const double e = std::stod(row.at("error")), ms = std::stod(row.at("cpu_ms"));
    EXPECT_TRUE(std::isfinite(e) && e >= 0) << name;
    EXPECT_TRUE(std::isfinite(ms) && ms >= 0) << name;
    EXPECT_EQ(row.at("error_unit"), "8-bit sRGB RMS");
    ASSERT_TRUE(row.at("is_default") == "0" || row.at("is_default") == "1") << name;
    if (row.at("is_default") == "1") {
      ++defaults;
      defaultSetting = name;
    }
    if (row.at("is_reference") == "1") {
      ++references;
      referenceSetting = name;
    }
    EXPECT_FALSE(rows.contains(name)) << "two rows named " << name;
    rows[name] = row;
  }
  ASSERT_EQ(defaults, 1);
  ASSERT_EQ(references, 1);
  EXPECT_EQ(std::stod(rows.at(referenceSetting).at("error")), 0.0);
  const auto& def = rows.at(defaultSetting);
  // The daemon's defaults: the sky's plan, transfer band 3 from 256 directions, a 2048 shadow map every frame.
  EXPECT_EQ(def.at("sky_bands"), "plan");
  EXPECT_EQ(def.at("bands_drawn"), "2");
  EXPECT_EQ(def.at("transfer_bands"), "3");
  EXPECT_EQ(def.at("bake_samples"), "256");
  EXPECT_EQ(def.at("shadow_map"), "2048");
  const double defaultError = std::stod(def.at("error"));
  EXPECT_GT(defaultError, 0.0);
  ASSERT_TRUE(rows.contains("shadow_pass=off") && rows.contains("sky_bands=0"));
  EXPECT_GT(std::stod(rows.at("shadow_pass=off").at("error")), defaultError + 1.0);
  EXPECT_GT(std::stod(rows.at("sky_bands=0").at("error")), defaultError);
  // The same-size error of the reference's own settings is 0 at every size they are drawn at.
  for (const auto& [name, row] : rows) {
    if (name.starts_with("reference settings at ")) {
      EXPECT_EQ(std::stod(row.at("error_same_size")), 0.0) << name;
    }
  }
  std::ifstream md(dir / "back_render.md");
  std::string line;
  ASSERT_TRUE(std::getline(md, line));
  EXPECT_EQ(line, "```sh");
  ASSERT_TRUE(std::getline(md, line));
  EXPECT_NE(line.find("--sweep"), std::string::npos) << line;
  fs::remove_all(dir);
}
