// facelight-sim session written twice (one thread, two threads) into temporary folders: the same bytes; and its truth
// self-consistent — each frame's front-camera sun is the ENU sun turned through the device's orientation and the
// board's front mount, the head-frame sun that turned through the head pose, to 1e-9; the recording's frames carry
// the truth's stamps; the back camera's own photometry (metadata, the board it embeds) and the real grey card's
// recorded pixels exactly its radiance through the recorded exposure; the ground light's truth columns consistent;
// the virtual card's find (grey_card.toml, .flprt) at its spot; the front camera's colour: the light's colour
// temperatures plausible (the clear sun warmer than its sky) and the white balance each front frame records the
// truth's. Skips where ../shared is absent (the face comes from the dev data).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "facelight/board/board_config.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/render/find_placement.hpp"
#include "facelight/render/procedural.hpp"
#include "facelight/synth/ground_render.hpp"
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
  for (const char* f : {"session.flrec", "truth.csv", "truth.json", "face_model.flfm", "back_camera.yaml",
                        "grey_card.flprt", "grey_card.toml"})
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
  // A colour camera with auto white balance; the skin's tint has Rec. 709 luminance 1 and is warm (R > G > B).
  EXPECT_EQ(fc["colour"], true);
  EXPECT_EQ(fc["white_balance"], "auto (grey world; white_balance_K recorded per frame)");
  const Vec3 tint(fc["skin_tint"][0].get<double>(), fc["skin_tint"][1].get<double>(), fc["skin_tint"][2].get<double>());
  EXPECT_NEAR(0.2126 * tint.x() + 0.7152 * tint.y() + 0.0722 * tint.z(), 1.0, 1e-12);
  EXPECT_GT(tint.x(), tint.y());
  EXPECT_GT(tint.y(), tint.z());
  // The back camera's own photometry (issue 28: not the front's), white balance fixed.
  const auto& bc = tj["cameras"]["back"];
  EXPECT_EQ(bc["response"], "gamma 2.2");
  EXPECT_DOUBLE_EQ(bc["f_number"].get<double>(), 2.2);
  EXPECT_DOUBLE_EQ(bc["calibration_cds_m2"].get<double>(), 1.0);
  EXPECT_EQ(bc["white_balance"], "fixed unity (daylight)");
  const double backN = bc["f_number"].get<double>(), backC = bc["calibration_cds_m2"].get<double>();
  // The grey cards: the real one on the ground, the virtual one's spot beside it (synth::defaultVirtualCard).
  const auto& cards = tj["grey_cards"];
  const auto& realCard = cards["real"];
  EXPECT_DOUBLE_EQ(realCard["size_m"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(realCard["albedo"][1].get<double>(), 0.18);
  EXPECT_DOUBLE_EQ(realCard["yaw_deg"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(cards["virtual"]["centre_m"][0].get<double>(), synth::defaultVirtualCard().centre.x());
  EXPECT_DOUBLE_EQ(realCard["centre_m"][1].get<double>(), synth::defaultRealCard().centre.y());
  EXPECT_DOUBLE_EQ(cards["virtual"]["size_m"].get<double>(), 0.2);
  EXPECT_EQ(cards["virtual"]["find"], "grey_card.toml");
  const Vec2 realCentre(realCard["centre_m"][0].get<double>(), realCard["centre_m"][1].get<double>());
  const double realOpenness = realCard["openness"].get<double>();
  EXPECT_GT(realOpenness, 0.95);
  EXPECT_LE(realOpenness, 1.0);
  EXPECT_EQ(names.back(), "white_balance_K");
  struct BackTruth {
    Iso3 T_marker_cam;
    double exposure_s, gain, sunLux, skyUpLux, sinElevation, sunlit;
  };
  std::map<std::int64_t, BackTruth> backTruth;  // by stamp: still frames with the marker in view
  std::size_t rows = 0, front = 0, withHead = 0, inView = 0;
  std::vector<std::int64_t> frontStamps;
  std::vector<std::pair<std::int32_t, double>> frontControls;
  std::vector<std::int32_t> frontWhiteBalance;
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
    if (row[col("stream")] == "back") {
      // The ground's light as the ground renderer lit it: its sun is the truth's (no cloud in this session), its
      // sky on the ground plane the SH irradiance, within 2 % of render/sky's exact horizontal illuminance; the shadow
      // ratio is theirs.
      const double gSun = std::stod(row[col("ground_sun_lux")]), gSky = std::stod(row[col("ground_sky_up_lux")]);
      EXPECT_NEAR(gSun, sunLux, 1e-6 * sunLux) << line;
      EXPECT_NEAR(gSky, std::stod(row[col("sky_horizontal_lux")]), 0.02 * gSky) << line;
      const double sinEl = std::sin(degToRad(std::stod(row[col("sun_elevation_deg")])));
      EXPECT_NEAR(std::stod(row[col("shadow_ratio")]), gSky / (gSun * sinEl + gSky), 1e-7) << line;
      const double sunlit = std::stod(row[col("real_card_sunlit")]);
      EXPECT_TRUE(sunlit >= 0 && sunlit <= 1) << line;
      // The back camera at f/2.2 and C = 1.0 on sunlit ground: a fraction of a millisecond.
      EXPECT_GE(std::stoi(row[col("exposure_us")]), 50) << line;
      EXPECT_LT(std::stoi(row[col("exposure_us")]), 1000) << line;
      if (row[col("motion")] == "still" && !row[col("marker_cam_x")].empty()) {
        BackTruth b;
        b.T_marker_cam = Iso3::Identity();
        b.T_marker_cam.linear() = quat(row, "qmc").normalized().toRotationMatrix();
        b.T_marker_cam.translation() = vec(row, "marker_cam");
        b.exposure_s = std::stoi(row[col("exposure_us")]) * 1e-6;
        b.gain = std::stod(row[col("analogue_gain")]);
        b.sunLux = gSun;
        b.skyUpLux = gSky;
        b.sinElevation = sinEl;
        b.sunlit = sunlit;
        backTruth[std::stoll(row[col("stamp_ns")])] = b;
      }
      for (const char* c : {"sun_cct_K", "ambient_cct_K", "lamp_cct_K", "white_balance_K"})
        EXPECT_TRUE(row[col(c)].empty()) << c << " on a back row: " << line;
      continue;
    }
    // The light's colour on the face: the clear sun at ~42° (render/sky's transmittance) a daylight of 4500–7000 K
    // where it reaches the face, the sky and the ground it lights bluer than it; no lamp in this scenario; the white
    // balance within the AWB's range.
    if (sunLux > 0) {
      const double sunCct = std::stod(row[col("sun_cct_K")]);
      EXPECT_GT(sunCct, 4500) << line;
      EXPECT_LT(sunCct, 7000) << line;
      EXPECT_GT(std::stod(row[col("ambient_cct_K")]), sunCct) << line;
    } else {
      EXPECT_TRUE(row[col("sun_cct_K")].empty()) << line;
    }
    EXPECT_TRUE(row[col("lamp_cct_K")].empty()) << line;
    frontWhiteBalance.push_back(std::stoi(row[col("white_balance_K")]));
    EXPECT_GE(frontWhiteBalance.back(), 2500) << line;
    EXPECT_LE(frontWhiteBalance.back(), 10000) << line;
    for (const char* c : {"ground_sun_lux", "ground_sky_up_lux", "real_card_sunlit", "shadow_ratio"})
      EXPECT_TRUE(row[col(c)].empty()) << c << " on a front row: " << line;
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
  std::vector<std::int32_t> whiteBalance;
  std::size_t colourFaces = 0;
  for (std::size_t i : (*reader)->recordsOfType(drivers::recording::RecordType::Frame)) {
    auto f = (*reader)->frame((*reader)->records()[i]);
    if (!f) continue;
    if (f->info.stream == "back") {
      EXPECT_FALSE(f->info.controls.whiteBalance_K);  // fixed at unity gains: no temperature recorded
      continue;
    }
    recorded.push_back(f->info.stamp.sinceEpoch.count());
    ASSERT_TRUE(f->info.controls.exposure_us && f->info.controls.analogueGain && f->info.controls.whiteBalance_K);
    controls.emplace_back(*f->info.controls.exposure_us, *f->info.controls.analogueGain);
    whiteBalance.push_back(*f->info.controls.whiteBalance_K);
    // The first front frame, its face in view at the picture's centre: a colour JPEG whose skin (a 9 x 9 block on
    // the face, B, G, R) is warm and whose sky (the top left corner, behind the head) is blue.
    if (colourFaces == 0) {
      const std::span<const std::uint8_t> jpeg = f->planes.at(0);
      const cv::Mat img = cv::imdecode(
          cv::Mat(1, static_cast<int>(jpeg.size()), CV_8U, const_cast<std::uint8_t*>(jpeg.data())), cv::IMREAD_COLOR);
      ASSERT_FALSE(img.empty());
      const cv::Scalar skin = cv::mean(img(cv::Rect(img.cols / 2 - 4, img.rows / 2 + 20, 9, 9)));
      EXPECT_GT(skin[2], skin[1] + 5) << "red over green on the skin";
      EXPECT_GT(skin[1], skin[0] + 5) << "green over blue on the skin";
      const cv::Scalar sky = cv::mean(img(cv::Rect(4, 4, 9, 9)));
      EXPECT_GT(sky[0], sky[2] + 5) << "blue over red in the sky";
      ++colourFaces;
    }
  }
  EXPECT_EQ(recorded, frontStamps);
  EXPECT_EQ(whiteBalance, frontWhiteBalance);  // the truth's white balance is the recorded frames'
  EXPECT_EQ(colourFaces, 1u);
  // The real card through the back camera's exposure: its recorded pixels (gamma 2.2 undone) are
  // 255 · L · t·g / (N²·C), L = 0.18/π · (E_sun sin(el) · V + E_sky(up) · O) in cd/m², on every still frame whose
  // marker is in view (a block of 9 x 9 pixels at the card's centre: noise and JPEG, within 1 % on this session).
  const double fx = bc["fx"].get<double>(), fy = bc["fy"].get<double>(), cx = bc["cx"].get<double>(),
               cy = bc["cy"].get<double>();
  std::size_t cardFrames = 0;
  for (std::size_t i : (*reader)->recordsOfType(drivers::recording::RecordType::Frame)) {
    auto f = (*reader)->frame((*reader)->records()[i]);
    if (!f || f->info.stream != "back") continue;
    const auto it = backTruth.find(f->info.stamp.sinceEpoch.count());
    if (it == backTruth.end() || it->second.sunlit < 1) continue;
    const BackTruth& b = it->second;
    const Vec3 pc = b.T_marker_cam.inverse() * Vec3(realCentre.x(), realCentre.y(), 0);
    ASSERT_GT(pc.z(), 0.5);
    const int u = static_cast<int>(std::lround(fx * pc.x() / pc.z() + cx)),
              v = static_cast<int>(std::lround(fy * pc.y() / pc.z() + cy));
    const std::span<const std::uint8_t> jpeg = f->planes.at(0);
    const cv::Mat img = cv::imdecode(
        cv::Mat(1, static_cast<int>(jpeg.size()), CV_8U, const_cast<std::uint8_t*>(jpeg.data())), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    ASSERT_TRUE(u >= 4 && v >= 4 && u + 4 < img.cols && v + 4 < img.rows) << u << "," << v;
    Vec3 mean = Vec3::Zero();  // B, G, R linear levels
    for (int y = v - 4; y <= v + 4; ++y)
      for (int x = u - 4; x <= u + 4; ++x)
        for (int k = 0; k < 3; ++k) mean[k] += 255 * std::pow(img.at<cv::Vec3b>(y, x)[k] / 255.0, 2.2) / 81;
    const double L = 0.18 / kPi * (b.sunLux * b.sinElevation + b.skyUpLux * realOpenness);
    const double want = 255 * L * b.exposure_s * b.gain / (backN * backN * backC);
    // In luminance (Rec. 709 of the linear B, G, R): the truth's lux are the light's luminance, and the sun and
    // the sky are not neutral in the renderer's RGB.
    const double got = 0.0722 * mean[0] + 0.7152 * mean[1] + 0.2126 * mean[2];
    EXPECT_NEAR(got, want, 0.02 * want) << "the real card at " << u << "," << v;
    ++cardFrames;
  }
  EXPECT_GE(cardFrames, 12u);  // the still segments, [0, 4), [23, 26) and [27.5, 30) of 30 s scaled to 2 s: ~19
  // The recording's metadata: the board it embeds carries the back camera's photometry under the board keys, and
  // the finds are the default site model and the virtual card, whose TOML places the baked grey card at its spot.
  const nlohmann::json meta = nlohmann::json::parse((*reader)->metadata().value_or("{}"));
  EXPECT_EQ(meta["finds"], nlohmann::json({"column_drum", "grey_card.toml"}));
  EXPECT_EQ(meta["cameras"]["back"], bc);
  auto board = board::parseBoardConfig(meta["board_toml"].get<std::string>(), "board_toml");
  ASSERT_TRUE(board) << board.error().message;
  EXPECT_EQ(board->back.response, "gamma 2.2");
  EXPECT_DOUBLE_EQ(board->back.fNumber, backN);
  EXPECT_DOUBLE_EQ(board->back.calibration_cds_m2, backC);
  auto find = prt::loadFind(tmp / "one" / "grey_card.toml");
  ASSERT_TRUE(find) << find.error().message;
  EXPECT_EQ(find->placement.name, "grey card");
  const Vec2 virtualCentre = synth::defaultVirtualCard().centre;
  EXPECT_LT((find->placement.translation_m - Vec3(virtualCentre.x(), virtualCentre.y(), 0)).norm(), 1e-9);
  EXPECT_EQ(find->asset.transfer.maxBand, 3);
  EXPECT_EQ(find->asset.transfer.samples, 256u);
  EXPECT_EQ(mesh::fingerprint(find->asset.mesh), mesh::fingerprint(mesh::greyCard(0.2f)));
  // The truth's exposure is the recording's frame controls (the gain to the truth's nine digits).
  ASSERT_EQ(controls.size(), frontControls.size());
  for (std::size_t i = 0; i < controls.size(); ++i) {
    EXPECT_EQ(controls[i].first, frontControls[i].first) << i;
    EXPECT_NEAR(controls[i].second, frontControls[i].second, 1e-8) << i;
  }
  fs::remove_all(tmp);
}
