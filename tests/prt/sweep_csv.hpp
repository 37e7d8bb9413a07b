#pragma once
// The sweeps' CSV files as the tests read them (prt_bake_sweep.csv: bake_sweep_test; back_render.csv: tests/gl
// back_render_sweep_test): the header's names, and each row by column name. Plain comma-separated fields, as the
// tools write them (no quoting); a row with another number of fields than the header fails the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace facelight::testing {

inline std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

struct SweepCsv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

inline SweepCsv readSweepCsv(const std::filesystem::path& p) {
  SweepCsv c;
  std::ifstream f(p);
  std::string line;
  if (!std::getline(f, line)) {
    ADD_FAILURE() << p << ": no header";
    return c;
  }
  c.header = splitCsvLine(line);
  while (std::getline(f, line)) {
    const auto cells = splitCsvLine(line);
    EXPECT_EQ(cells.size(), c.header.size()) << p << ": " << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < cells.size() && i < c.header.size(); ++i) row[c.header[i]] = cells[i];
    c.rows.push_back(row);
  }
  return c;
}

/// The report's leading columns, in order.
inline const std::vector<std::string>& sweepLeadingColumns() {
  static const std::vector<std::string> k = {"setting", "is_default", "error", "error_unit", "cpu_ms"};
  return k;
}

}  // namespace facelight::testing
