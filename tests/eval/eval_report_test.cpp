// facelight-eval's summaries and report files on hand-made results: the statistics the tables print, the JSON the
// issue specifies and the regression scripts read, and the per-image CSV.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "facelight/face/pose.hpp"
#include "report.hpp"
#include "yaleb_eval.hpp"

namespace facelight::eval {
namespace {

ImageResult image(double error_deg, double offAxis_deg, bool failed = false) {
  ImageResult r;
  r.subject = "yaleB01";
  r.file = "f.pgm";
  r.error_deg = error_deg;
  r.trueOffAxis_deg = offAxis_deg;
  r.failed = failed;
  r.ms = 2;
  return r;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        field += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(field), field.clear();
    } else {
      field += c;
    }
  }
  out.push_back(field);
  return out;
}

TEST(EvalReport, TheTablesSayWhyImagesFailedMostFrequentFirst) {
  ConfigResult r;
  r.config.name = "shading";
  r.config.knobs = "default";
  r.images = {image(3, 10), image(0, 10, true), image(0, 10, true), image(0, 100, true)};
  r.images[1].failure = "640x480 is not the model's 168x192 aligned crop";
  r.images[2].failure = r.images[1].failure;
  r.images[3].failure = "no face found";
  const std::string md = markdownTables({r});
  const auto table = md.find("### Failures by reason");
  ASSERT_NE(table, std::string::npos) << md;
  const auto crop = md.find("| shading | 2 | 640x480 is not the model's 168x192 aligned crop |", table);
  const auto face = md.find("| shading | 1 | no face found |", table);
  EXPECT_NE(crop, std::string::npos) << md;
  EXPECT_NE(face, std::string::npos) << md;
  EXPECT_LT(crop, face);
  ConfigResult clean = r;
  clean.images = {image(3, 10)};
  EXPECT_EQ(markdownTables({clean}).find("Failures by reason"), std::string::npos);
}

TEST(EvalSummary, QuantilesInterpolateAndAFailureCountsAsTheWorstAnswer) {
  std::vector<ImageResult> r;
  for (int e = 1; e <= 9; ++e) r.push_back(image(e, 30));
  r.push_back(image(0, 30, true));  // failed: counted as 180°, never dropped
  const Summary s = summarise(r);
  EXPECT_EQ(s.n, 10u);
  EXPECT_EQ(s.failures, 1u);
  EXPECT_DOUBLE_EQ(s.median, 5.5);                // sorted 1..9, 180: halfway between the 5th and 6th
  EXPECT_NEAR(s.p90, 9 + 0.1 * (180 - 9), 1e-9);  // position 8.1
  EXPECT_DOUBLE_EQ(s.mean, (45.0 + 180.0) / 10);
  EXPECT_DOUBLE_EQ(s.msPerFrame, 2);
  // The off-axis bins are half-open [min, max).
  r.push_back(image(50, 90));
  EXPECT_EQ(summarise(r, 70, 90).n, 0u);
  EXPECT_EQ(summarise(r, 90, 1e9).n, 1u);
  EXPECT_EQ(summarise({}).n, 0u);
}

TEST(EvalReport, JsonHasTheIssuesFields) {
  ConfigResult c;
  c.config.name = "shading";
  c.config.knobs = "default";
  c.images = {image(2, 10), image(4, 10), image(6, 50)};
  const nlohmann::json j = nlohmann::json::parse(summaryJson({c}));
  ASSERT_EQ(j.at("estimators").size(), 1u);
  const auto& e = j["estimators"][0];
  EXPECT_EQ(e.at("name"), "shading");
  EXPECT_EQ(e.at("n"), 3);
  EXPECT_EQ(e.at("failures"), 0);
  EXPECT_DOUBLE_EQ(e.at("median_deg").get<double>(), 4);
  EXPECT_DOUBLE_EQ(e.at("mean_deg").get<double>(), 4);
  EXPECT_NEAR(e.at("p90_deg").get<double>(), 5.6, 1e-9);
  EXPECT_DOUBLE_EQ(e.at("ms_per_frame").get<double>(), 2);
  EXPECT_FALSE(e.contains("found"));  // only with --align detect
}

TEST(EvalReport, PerImageCsvRowsMatchTheHeaderAndQuoteTheFailure) {
  ConfigResult c;
  c.config.name = "shading";
  ImageResult ok = image(3.25, 20);
  ok.truth = cameraFromAzimuthElevation(degToRad(20), degToRad(10));
  ok.estimate = cameraFromAzimuthElevation(degToRad(23), degToRad(10));
  ok.readPose = face::rotationFromYawPitchRoll(0, degToRad(4), 0);
  ok.intensity = 123.5;
  ok.residualRms = 4.25;
  ok.spread = degToRad(1.5);
  ok.confidence = 0.75;
  ImageResult bad = image(0, 20, true);
  bad.failure = "no face found, \"black\"";
  c.images = {ok, bad};
  std::istringstream csv(perImageCsv(c));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> header = split(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* name : {"subject", "est_az_deg", "error_deg", "failed", "read_pitch_deg", "intensity",
                           "residual_rms", "spread_deg", "confidence", "failure"})
    ASSERT_TRUE(col.count(name)) << name;
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> a = split(line);
  ASSERT_EQ(a.size(), header.size());
  EXPECT_EQ(a[col["failed"]], "0");
  EXPECT_NEAR(std::stod(a[col["est_az_deg"]]) - std::stod(a[col["true_az_deg"]]), 3.0, 0.011);
  EXPECT_NEAR(std::stod(a[col["read_pitch_deg"]]), 4.0, 0.01);
  EXPECT_NEAR(std::stod(a[col["read_yaw_deg"]]), 0.0, 0.01);
  EXPECT_DOUBLE_EQ(std::stod(a[col["intensity"]]), 123.5);
  EXPECT_DOUBLE_EQ(std::stod(a[col["residual_rms"]]), 4.25);
  EXPECT_DOUBLE_EQ(std::stod(a[col["spread_deg"]]), 1.5);
  EXPECT_DOUBLE_EQ(std::stod(a[col["confidence"]]), 0.75);
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> b = split(line);
  ASSERT_EQ(b.size(), header.size());
  EXPECT_EQ(b[col["failed"]], "1");
  EXPECT_EQ(b[col["failure"]], "no face found, \"black\"");
  EXPECT_FALSE(std::getline(csv, line));
}

}  // namespace
}  // namespace facelight::eval
