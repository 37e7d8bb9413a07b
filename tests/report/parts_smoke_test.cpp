// Every part of the report (firmware/report/parts.cpp) at its smoke size, with this build's programs: the command
// runs, its output has the columns the part's reader needs, and every stage table it gives is valid (one shipped
// default, finite numbers). A tool renamed, a subcommand or option removed, a CSV column renamed: this fails, naming
// the part and the reason. Parts that read ../shared skip, visibly, when it is absent.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>

#include "parts.hpp"

namespace facelight_build_paths {
const char* program(const char* target);
}

namespace {

namespace fs = std::filesystem;
using namespace facelight::report;

class ReportPart : public ::testing::TestWithParam<std::string> {};

TEST_P(ReportPart, RunsAndParsesAtSmokeSize) {
  const Part* part = nullptr;
  for (const auto& p : parts())
    if (p.id == GetParam()) part = &p;
  ASSERT_NE(part, nullptr);
  Context ctx;
  ctx.source = FACELIGHT_SOURCE_DIR;
  ctx.shared = FACELIGHT_SHARED_DIR;
  ctx.program = [](const std::string& t) { return fs::path(facelight_build_paths::program(t.c_str())); };
  ctx.size = Size::Smoke;
  const fs::path dir = fs::temp_directory_path() / ("facelight_report_" + part->id + "_" + std::to_string(getpid()));
  auto run = runPart(*part, ctx, dir);
  ASSERT_TRUE(run) << run.error().message;
  if (run->skipped) GTEST_SKIP() << part->id << ": " << run->skipReason;
  EXPECT_TRUE(!run->output.stages.empty() || !run->output.markdown.empty()) << part->id << " gave nothing";
  for (const auto& t : run->output.stages) {
    EXPECT_FALSE(t.command.empty()) << t.id;
    EXPECT_GE(t.points.size(), 2u) << t.id << ": a sweep of one setting is no sweep";
  }
  fs::remove_all(dir);
}

std::vector<std::string> partIds() {
  std::vector<std::string> ids;
  for (const auto& p : parts()) ids.push_back(p.id);
  return ids;
}

INSTANTIATE_TEST_SUITE_P(Parts, ReportPart, ::testing::ValuesIn(partIds()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           std::string n = i.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(ReportParts, IdsAreUniqueAndEachHasACommandAndAReader) {
  std::set<std::string> ids;
  for (const auto& p : parts()) {
    EXPECT_TRUE(ids.insert(p.id).second) << p.id;
    EXPECT_TRUE(p.commands && p.read) << p.id;
    EXPECT_FALSE(p.size.empty()) << p.id;
  }
}

}  // namespace
