// facelight-stageeval as a program: each subcommand at --size smoke into a scratch folder; the CSV has the common
// leading columns, one default row, finite errors, and a property of the stage that can fail (stride 1 reproduces
// the double reference; the daemon's pose filter beats the raw measurement); bad input exits 2.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exitCode = -1;
  std::string output;
};

RunResult run(const std::string& args) {
  RunResult r;
  const std::string cmd = std::string(FACELIGHT_STAGEEVAL_TOOL) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int status = pclose(p);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path scratchDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("facelight_stageeval_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

Csv readCsv(const fs::path& file) {
  Csv csv;
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    EXPECT_EQ(f.size(), csv.header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < f.size() && i < csv.header.size(); ++i) row[csv.header[i]] = f[i];
    csv.rows.push_back(row);
  }
  return csv;
}

double number(const std::map<std::string, std::string>& row, const std::string& column) {
  const auto it = row.find(column);
  if (it == row.end()) return NAN;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return NAN;
  }
}

/// The checks every stage's table passes; returns the rows by setting.
std::map<std::string, std::map<std::string, std::string>> checkCommonShape(const fs::path& csvFile,
                                                                           const std::string& unit) {
  const Csv csv = readCsv(csvFile);
  const std::vector<std::string> lead = {"setting", "is_default", "error", "error_unit", "cpu_ms"};
  EXPECT_GE(csv.header.size(), lead.size());
  for (std::size_t i = 0; i < lead.size() && i < csv.header.size(); ++i) EXPECT_EQ(csv.header[i], lead[i]);
  EXPECT_GE(csv.rows.size(), 5u);
  int defaults = 0;
  std::map<std::string, std::map<std::string, std::string>> bySetting;
  for (const auto& row : csv.rows) {
    const std::string& setting = row.at("setting");
    EXPECT_TRUE(row.at("is_default") == "0" || row.at("is_default") == "1") << setting;
    defaults += row.at("is_default") == "1" ? 1 : 0;
    EXPECT_TRUE(std::isfinite(number(row, "error")) && number(row, "error") >= 0) << setting;
    EXPECT_TRUE(std::isfinite(number(row, "cpu_ms")) && number(row, "cpu_ms") >= 0) << setting;
    EXPECT_EQ(row.at("error_unit"), unit) << setting;
    EXPECT_TRUE(bySetting.emplace(setting, row).second) << "two rows named " << setting;
  }
  EXPECT_EQ(defaults, 1);
  return bySetting;
}

std::string firstLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

/// Runs `subcommand --size smoke` into `dir`; checks the exit code, the .md's first line and the CSV's common shape.
std::map<std::string, std::map<std::string, std::string>> runSmoke(const std::string& subcommand, const fs::path& dir,
                                                                   const std::string& stem, const std::string& unit) {
  const std::string args = subcommand + " --size smoke --out " + dir.string();
  const RunResult r = run(args);
  EXPECT_EQ(r.exitCode, 0) << r.output;
  if (r.exitCode != 0) return {};
  EXPECT_EQ(firstLine(dir / (stem + ".md")), "Command: `facelight-stageeval " + args + "`");
  return checkCommonShape(dir / (stem + ".csv"), unit);
}

TEST(StageEvalTool, TonemapSmoke) {
  const fs::path dir = scratchDir("tonemap");
  const auto rows = runSmoke("tonemap", dir, "tonemap", "display_rms");
  ASSERT_TRUE(rows.count("stride=1 white=inf accum=double") && rows.count("stride=1 white=auto accum=double"));
  EXPECT_EQ(rows.at("stride=1 white=inf accum=double").at("is_default"), "1");
  // Stride 1 in double is the reference up to the float per-pixel operator (tonemap_gles_test: ~2e-7).
  for (const char* s : {"stride=1 white=inf accum=double", "stride=1 white=auto accum=double"}) {
    EXPECT_LE(number(rows.at(s), "error"), 1e-6) << s;
    EXPECT_LE(number(rows.at(s), "error_max"), 1e-5) << s;
    EXPECT_LE(number(rows.at(s), "logavg_relerr_max"), 1e-12) << s;
  }
  // Sampling 1 pixel in 256 must cost something on the synthetic frame's pixel grain.
  ASSERT_TRUE(rows.count("stride=16 white=inf accum=double"));
  EXPECT_GT(number(rows.at("stride=16 white=inf accum=double"), "logavg_relerr_synthetic-1e6"), 1e-6);
  fs::remove_all(dir);
}

TEST(StageEvalTool, PoseFilterSmoke) {
  const fs::path dir = scratchDir("pose");
  const auto rows = runSmoke("pose-filter", dir, "pose_filter", "deg_rms");
  ASSERT_TRUE(rows.count("no filter (raw)"));
  const std::map<std::string, std::string>* def = nullptr;
  for (const auto& [setting, row] : rows)
    if (row.at("is_default") == "1") def = &row;
  ASSERT_NE(def, nullptr);
  const auto& raw = rows.at("no filter (raw)");
  EXPECT_TRUE(std::isfinite(number(*def, "position_rms_mm")));
  // The filter gates the outliers and averages the noise: the default beats the raw solve in rotation.
  EXPECT_LT(number(*def, "error"), number(raw, "error"));
  EXPECT_GT(number(*def, "cpu_ms"), 0.0);
  fs::remove_all(dir);
}

TEST(StageEvalTool, BadInputExitsTwo) {
  const fs::path dir = scratchDir("bad");
  EXPECT_EQ(run("tonemap --size smoke --probes " + (dir / "absent").string() + " --out " + dir.string()).exitCode, 2);
  std::ofstream(dir / "file") << "x";
  EXPECT_EQ(run("pose-filter --size smoke --out " + (dir / "file" / "sub").string()).exitCode, 2);
  EXPECT_EQ(run("pose-filter --size huge --out " + dir.string()).exitCode, 2);
  EXPECT_EQ(run("frobnicate --out " + dir.string()).exitCode, 2);
  EXPECT_EQ(run("tonemap --size smoke").exitCode, 2) << "--out is required";
  fs::remove_all(dir);
}

}  // namespace
