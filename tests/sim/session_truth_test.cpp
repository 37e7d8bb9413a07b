// facelight-sim session written twice (one thread, two threads) into temporary folders: the same bytes; and its truth
// self-consistent — each frame's front-camera sun is the ENU sun turned through the device's orientation and the
// board's front mount, the head-frame sun that turned through the head pose, to 1e-9; the recording's frames carry
// the truth's stamps. Skips where ../shared is absent (the face comes from the dev data).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facelight/drivers/recording/reader.hpp"
#include "session.hpp"

namespace fs = std::filesystem;
using namespace facelight;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

sim::GenerateOptions options(const fs::path& out, int threads) {
  sim::GenerateOptions o;
  o.plan.seconds = 2;
  o.plan.seed = 7;
  o.out = out.string();
  o.data = (fs::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev").string();
  o.subject = "yaleB02";
  o.board = (fs::path(FACELIGHT_SOURCE_DIR) / "board/devkit.toml").string();
  o.shippedFaceModel = (fs::path(FACELIGHT_SOURCE_DIR) / "assets/face_model.flfm").string();
  // The face model without the subject is cached beside the other session tests' (build/sim-cache).
  o.cache = (fs::read_symlink("/proc/self/exe").parent_path() / "../../sim-cache").lexically_normal().string();
  o.threads = threads;
  o.force = true;
  return o;
}

}  // namespace

TEST(SessionGenerator, IsByteIdenticalWhateverTheThreadsAndItsTruthIsSelfConsistent) {
  if (!fs::exists(fs::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev"))
    GTEST_SKIP() << "no face data under " << FACELIGHT_SHARED_DIR;
  const fs::path tmp = fs::temp_directory_path() / ("facelight_sim_test_" + std::to_string(::getpid()));
  ASSERT_EQ(sim::generateSession(options(tmp / "one", 1)), 0);
  ASSERT_EQ(sim::generateSession(options(tmp / "two", 2)), 0);
  for (const char* f : {"session.flrec", "truth.csv", "truth.json", "face_model.flfm", "back_camera.yaml"})
    EXPECT_TRUE(slurp(tmp / "one" / f) == slurp(tmp / "two" / f)) << f << " differs between 1 and 2 threads";

  const nlohmann::json tj = nlohmann::json::parse(slurp(tmp / "one" / "truth.json"));
  Mat3 R_device_front;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_device_front(r, c) = tj["mounts"]["front"]["R"][r][c].get<double>();
  std::ifstream csv(tmp / "one" / "truth.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "# facelight-session-truth 1");
  std::getline(csv, line);
  const std::vector<std::string> names = split(line);
  auto col = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    EXPECT_NE(it, names.end()) << n;
    return static_cast<std::size_t>(it - names.begin());
  };
  auto vec = [&](const std::vector<std::string>& row, const std::string& prefix) {
    return Vec3(std::stod(row[col(prefix + "_x")]), std::stod(row[col(prefix + "_y")]),
                std::stod(row[col(prefix + "_z")]));
  };
  auto quat = [&](const std::vector<std::string>& row, const std::string& p) {
    return Quat(std::stod(row[col(p + "_w")]), std::stod(row[col(p + "_x")]), std::stod(row[col(p + "_y")]),
                std::stod(row[col(p + "_z")]));
  };
  // The front camera's photometry as the replay reads it (cameras.front: response, f-number, calibration).
  const auto& fc = tj["cameras"]["front"];
  EXPECT_EQ(fc["response"], "gamma 2.2");
  EXPECT_DOUBLE_EQ(fc["f_number"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(fc["calibration_cds_m2"].get<double>(), 1.2);
  std::size_t rows = 0, front = 0, withHead = 0, inView = 0;
  std::vector<std::int64_t> frontStamps;
  std::vector<std::pair<std::int32_t, double>> frontControls;
  while (std::getline(csv, line)) {
    const auto row = split(line);
    ASSERT_EQ(row.size(), names.size()) << line;
    ++rows;
    const Quat q = quat(row, "qwd");
    EXPECT_NEAR(q.norm(), 1.0, 1e-8);
    const Vec3 sunEnu = vec(row, "sun_enu"), sunFront = vec(row, "sun_front");
    // The truth is written with %.9g: nine significant digits.
    EXPECT_LT((R_device_front.transpose() * (q.normalized().conjugate() * sunEnu) - sunFront).norm(), 1e-8) << line;
    EXPECT_NEAR(std::asin(sunEnu.z()), degToRad(std::stod(row[col("sun_elevation_deg")])), 1e-8);
    // The sun's illuminance: render/sky's clear sun (a 2-s session at the default morning: ~80 klux at ~42°) where
    // it reaches the user, else 0; the sky's some 10-40 klux.
    const double sunLux = std::stod(row[col("sun_lux")]), clearLux = std::stod(row[col("sun_clear_lux")]);
    EXPECT_GT(clearLux, 50000) << line;
    EXPECT_LT(clearLux, 110000) << line;
    EXPECT_TRUE(sunLux == 0 || sunLux == clearLux) << line;
    EXPECT_EQ(sunLux > 0, row[col("sun_visible")] == "1") << line;
    EXPECT_GT(std::stod(row[col("sky_horizontal_lux")]), 5000) << line;
    if (row[col("stream")] != "front") continue;
    ++front;
    frontStamps.push_back(std::stoll(row[col("stamp_ns")]));
    frontControls.emplace_back(std::stoi(row[col("exposure_us")]), std::stod(row[col("analogue_gain")]));
    // A sunlit face at f/2 and ISO 100: a fraction of a millisecond at about unity gain.
    EXPECT_GE(frontControls.back().first, 50) << line;
    EXPECT_LT(frontControls.back().first, 2000) << line;
    EXPECT_GE(frontControls.back().second, 1.0) << line;
    if (row[col("face_in_view")] == "1") ++inView;
    if (row[col("qch_w")].empty()) continue;
    ++withHead;
    EXPECT_LT((quat(row, "qch").normalized().conjugate() * sunFront - vec(row, "sun_head")).norm(), 1e-8) << line;
  }
  EXPECT_EQ(rows, 120u);  // 2 s, 30 + 30 fps
  EXPECT_EQ(front, 60u);
  EXPECT_EQ(withHead, inView);  // the head pose is the truth's exactly where the face is in view
  EXPECT_LT(inView, front);     // it leaves in [23.5, 25.5) of 30 s, scaled: [1.567, 1.7) s of 2
  // The recording's front frames carry exactly the truth's stamps, in order.
  auto reader = drivers::recording::RecordingReader::open((tmp / "one" / "session.flrec").string());
  ASSERT_TRUE(reader) << reader.error().message;
  std::vector<std::int64_t> recorded;
  std::vector<std::pair<std::int32_t, double>> controls;
  for (std::size_t i : (*reader)->recordsOfType(drivers::recording::RecordType::Frame))
    if (auto f = (*reader)->frame((*reader)->records()[i]); f && f->info.stream == "front") {
      recorded.push_back(f->info.stamp.sinceEpoch.count());
      ASSERT_TRUE(f->info.controls.exposure_us && f->info.controls.analogueGain);
      controls.emplace_back(*f->info.controls.exposure_us, *f->info.controls.analogueGain);
    }
  EXPECT_EQ(recorded, frontStamps);
  // The truth's exposure is the recording's frame controls (the gain to the truth's nine digits).
  ASSERT_EQ(controls.size(), frontControls.size());
  for (std::size_t i = 0; i < controls.size(); ++i) {
    EXPECT_EQ(controls[i].first, frontControls[i].first) << i;
    EXPECT_NEAR(controls[i].second, frontControls[i].second, 1e-8) << i;
  }
  fs::remove_all(tmp);
}
