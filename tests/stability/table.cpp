// The row recorder and the suite's main (table.hpp): rows per test case into $FACELIGHT_STABILITY_ROWS, and
// --collect to join them into the table.
#include "table.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace facelight::stability {
namespace {

std::vector<Row>& pending() {
  static std::vector<Row> rows;  // the current test case's rows (one test runs at a time in a gtest process)
  return rows;
}

std::string clean(std::string s) {
  for (char& c : s)
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  return s;
}

const char* kColumns[] = {"component",     "case",         "input",     "reference",
                          "error, double", "error, float", "criterion", "verdict"};

std::vector<std::string> fields(const Row& r) {
  return {r.component, r.name, r.input, r.reference, r.dbl, r.flt, r.criterion, r.ok ? "pass" : "FAIL"};
}

std::string fileName(const std::string& suite, const std::string& test) {
  std::string n = suite + "." + test + ".tsv";
  for (char& c : n)
    if (c == '/') c = '_';  // parameterised names
  return n;
}

class RowWriter : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override { pending().clear(); }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    const char* dir = std::getenv("FACELIGHT_STABILITY_ROWS");
    if (dir == nullptr || *dir == '\0' || pending().empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    std::ofstream out(std::filesystem::path(dir) / fileName(info.test_suite_name(), info.name()));
    for (const Row& r : pending()) {
      const auto f = fields(r);
      for (std::size_t i = 0; i < f.size(); ++i) out << (i ? "\t" : "") << clean(f[i]);
      out << "\n";
    }
    if (!out) std::fprintf(stderr, "stability: cannot write the rows of %s into %s\n", info.name(), dir);
  }
};

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string mdField(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

/// Joins the rows of every registered test case, in the registry's order, into a markdown and a CSV table.
int collect(const std::string& dir, const std::vector<std::string>& outputs) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> missing;
  int failed = 0;
  const auto* unit = ::testing::UnitTest::GetInstance();
  for (int s = 0; s < unit->total_test_suite_count(); ++s) {
    const auto* suite = unit->GetTestSuite(s);
    for (int t = 0; t < suite->total_test_count(); ++t) {
      const auto* info = suite->GetTestInfo(t);
      std::ifstream in(std::filesystem::path(dir) / fileName(suite->name(), info->name()));
      if (!in) {
        missing.push_back(std::string(suite->name()) + "." + info->name());
        continue;
      }
      for (std::string line; std::getline(in, line);) {
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string x; std::getline(ss, x, '\t');) f.push_back(x);
        if (f.size() != std::size(kColumns)) continue;
        failed += f.back() == "pass" ? 0 : 1;
        rows.push_back(std::move(f));
      }
    }
  }
  for (const std::string& path : outputs) {
    std::ofstream out(path);
    const bool csv = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
    for (std::size_t i = 0; i < std::size(kColumns); ++i)
      out << (csv ? (i ? "," : "") : "| ") << (csv ? csvField(kColumns[i]) : std::string(kColumns[i]))
          << (csv ? "" : " ");  // "error, double" holds a comma: quoted in the CSV
    out << (csv ? "\n" : "|\n");
    if (!csv) {
      for (std::size_t i = 0; i < std::size(kColumns); ++i) out << "|---";
      out << "|\n";
    }
    for (const auto& f : rows) {
      for (std::size_t i = 0; i < f.size(); ++i)
        out << (csv ? (i ? "," : "") : "| ") << (csv ? csvField(f[i]) : mdField(f[i])) << (csv ? "" : " ");
      out << (csv ? "\n" : "|\n");
    }
    if (!out) {
      std::fprintf(stderr, "stability: cannot write %s\n", path.c_str());
      return 1;
    }
  }
  std::printf("stability table: %zu rows, %d failing, %zu test cases without rows%s", rows.size(), failed,
              missing.size(), missing.empty() ? "\n" : ":");
  for (const auto& m : missing) std::printf(" %s", m.c_str());
  if (!missing.empty()) std::printf("\n");
  for (const std::string& path : outputs) std::printf("  %s\n", path.c_str());
  return failed == 0 ? 0 : 1;
}

}  // namespace

void record(const Row& row) {
  pending().push_back(row);
  EXPECT_TRUE(row.ok) << row.component << " / " << row.name << ": input " << row.input << ", reference "
                      << row.reference << ", double " << row.dbl << ", float " << row.flt << ", criterion "
                      << row.criterion;
}

std::string sci(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

}  // namespace facelight::stability

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (argc >= 3 && std::strcmp(argv[1], "--collect") == 0) {
    std::vector<std::string> outputs(argv + 3, argv + argc);
    if (const char* extra = std::getenv("FACELIGHT_STABILITY_TABLE"); extra != nullptr && *extra != '\0')
      outputs.emplace_back(extra);
    return facelight::stability::collect(argv[2], outputs);
  }
  ::testing::UnitTest::GetInstance()->listeners().Append(new facelight::stability::RowWriter);
  return RUN_ALL_TESTS();
}
