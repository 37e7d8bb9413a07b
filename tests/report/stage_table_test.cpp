// The report's common table (firmware/report/stage_table.hpp) on hand-made input: the CSV reader (RFC 4180 quotes,
// ragged rows, unterminated quotes, named columns), numbers, the Pareto front against one worked out by hand, the
// checks a stage table must pass, and the files it is written as.
#include "stage_table.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

namespace {

using namespace facelight::report;

TEST(ReportCsv, ReadsQuotedFieldsWithCommasQuotesAndNewlines) {
  auto csv = parseCsv("a,\"b, c\",d\r\n1,\"say \"\"hi\"\"\",\"two\nlines\"\n\n2,,x\n", "t.csv");
  ASSERT_TRUE(csv) << csv.error().message;
  ASSERT_EQ(csv->header, (std::vector<std::string>{"a", "b, c", "d"}));
  ASSERT_EQ(csv->rows.size(), 2u);
  EXPECT_EQ(csv->rows[0][1], "say \"hi\"");
  EXPECT_EQ(csv->rows[0][2], "two\nlines");
  EXPECT_EQ(csv->rows[1][1], "");
  EXPECT_EQ(*csv->column("b, c"), 1u);
  auto missing = csv->column("e");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("the columns: a, b, c, d"), std::string::npos) << missing.error().message;
}

TEST(ReportCsv, RefusesRaggedRowsUnclosedQuotesAndEmptyFiles) {
  auto ragged = parseCsv("a,b\n1,2\n3\n", "r.csv");
  ASSERT_FALSE(ragged);
  EXPECT_NE(ragged.error().message.find("r.csv: record 3 has 1 fields"), std::string::npos);
  auto open = parseCsv("a,b\n1,\"2\n", "q.csv");
  ASSERT_FALSE(open);
  EXPECT_NE(open.error().message.find("not closed"), std::string::npos);
  EXPECT_FALSE(parseCsv("", "e.csv"));
  EXPECT_FALSE(readCsv("/nonexistent/facelight/x.csv"));
}

TEST(ReportCsv, NumbersAreWholeFieldsOnly) {
  EXPECT_DOUBLE_EQ(*parseNumber(" 1.5e-3 ", "x"), 1.5e-3);
  EXPECT_DOUBLE_EQ(*parseNumber("-2", "x"), -2.0);
  EXPECT_FALSE(parseNumber("", "x"));
  EXPECT_FALSE(parseNumber("1.5ms", "x"));
  EXPECT_FALSE(parseNumber("-", "x"));
  auto nan = parseNumber("nan", "x");  // from_chars reads it; validate() refuses it in a table
  ASSERT_TRUE(nan);
  EXPECT_TRUE(std::isnan(*nan));
}

// A hand-drawn case: (error, ms) points; the front by hand is a, b, d (and e, tied with d); c is dominated by b
// (slower and worse), f by a (same time, worse).
std::vector<Point> handPoints() {
  return {{"a", 10, 1, false}, {"b", 5, 2, true},  {"c", 6, 3, false},
          {"d", 1, 8, false},  {"e", 1, 8, false}, {"f", 12, 1, false}};
}

TEST(ReportPareto, MatchesTheFrontWorkedOutByHand) {
  EXPECT_EQ(paretoFront(handPoints()), (std::vector<bool>{true, true, false, true, true, false}));
  EXPECT_EQ(paretoFront({}), std::vector<bool>{});
  EXPECT_EQ(paretoFront({{"only", 3, 3, true}}), std::vector<bool>{true});
}

StageTable handTable() {
  StageTable t;
  t.id = "hand";
  t.title = "Hand";
  t.errorLabel = "err";
  t.command = "facelight-x --y";
  t.points = handPoints();
  t.points[4].setting = "e";
  return t;
}

TEST(ReportTable, ValidatesOneDefaultFiniteNumbersUniqueSettings) {
  StageTable t = handTable();
  EXPECT_TRUE(validate(t));
  t.points[0].isDefault = true;
  EXPECT_FALSE(validate(t));  // two defaults
  t = handTable();
  t.points[1].isDefault = false;
  EXPECT_FALSE(validate(t));  // none
  t = handTable();
  t.points[2].error = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(t));
  t = handTable();
  t.points[2].cpuMs = -1;
  EXPECT_FALSE(validate(t));
  t = handTable();
  t.points[3].setting = "a";
  EXPECT_FALSE(validate(t));
  t.points.clear();
  EXPECT_FALSE(validate(t));
}

TEST(ReportTable, SaysWhereTheDefaultStands) {
  StageTable t = handTable();
  EXPECT_EQ(defaultStanding(t), "The shipped default is on the Pareto front");
  t.points[1].isDefault = false;
  t.points[2].isDefault = true;  // c: dominated by b (the nearest in time of those that dominate it)
  EXPECT_EQ(defaultStanding(t), "The shipped default is dominated by `b` (5.00 at 2.00 ms against 6.00 at 3.00 ms)");
}

TEST(ReportTable, WritesCsvMarkdownAndPicture) {
  const StageTable t = handTable();
  const std::string csv = toCsv(t);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "setting,is_default,on_front,error,cpu_ms");
  EXPECT_NE(csv.find("\nb,1,1,5,2\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nc,0,0,6,3\n"), std::string::npos) << csv;
  auto back = parseCsv(csv, "back");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->rows.size(), t.points.size());
  const std::string md = toMarkdown(t, "hand.png");
  EXPECT_NE(md.find("| **b (default)** | 5.00 | 2.00 | ◆ |"), std::string::npos) << md;
  EXPECT_NE(md.find("`facelight-x --y`"), std::string::npos);
  EXPECT_NE(md.find("![Hand](hand.png)"), std::string::npos);
  // Rows by time: a (1 ms) before b (2 ms) before d (8 ms).
  EXPECT_LT(md.find("| a |"), md.find("| **b"));
  EXPECT_LT(md.find("| **b"), md.find("| d |"));
  const auto png = std::filesystem::temp_directory_path() / ("facelight_report_" + std::to_string(getpid()) + ".png");
  ASSERT_TRUE(writePlot(t, png));
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::filesystem::remove(png);
  EXPECT_FALSE(writePlot(t, "/nonexistent/facelight/x.png"));
}

}  // namespace
