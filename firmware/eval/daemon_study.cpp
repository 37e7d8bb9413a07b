#include "daemon_study.hpp"

#include <time.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "facelight/daemon/front_path.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/geo/solar.hpp"

namespace facelight::eval {
namespace {

double threadCpuMs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

std::string row(const std::string& name, const std::vector<ImageResult>& r) {
  const Summary s = summarise(r);
  char buf[256];
  std::snprintf(buf, sizeof buf, "| %s | %zu | %zu | %.2f | %.2f | %.2f | %.1f |\n", name.c_str(), s.n, s.failures,
                s.median, s.mean, s.p90, s.msPerFrame);
  return buf;
}

// The device (front camera = device) orientation under which the world direction `sun` is seen in the camera at
// `light`: the level camera looking north (x east, y down, z north) turned by the smallest rotation that carries
// its view of `light` onto the sun.
geo::DeviceOrientation orientationFor(const Vec3& light, const Vec3& sun) {
  Mat3 level;
  level.col(0) = Vec3(1, 0, 0);
  level.col(1) = Vec3(0, 0, -1);
  level.col(2) = Vec3(0, 1, 0);
  const Quat turn = Quat::FromTwoVectors(level * light.normalized(), sun.normalized());
  geo::DeviceOrientation o;
  o.R_world_device = (turn * Quat(level)).normalized();
  return o;
}

}  // namespace

int runDaemonStudy(const YaleEvaluation& ev, const DaemonStudySettings& st, const std::string& reportDir,
                   const std::string& jsonFile) {
  auto landmarks = face::DlibLandmarkModel::load();
  if (!landmarks) {
    std::fprintf(stderr, "facelight-eval --daemon: %s\n", landmarks.error().message.c_str());
    return 1;
  }
  const datasets::YaleDataset& ds = ev.dataset();
  // Per phase of the learning path, and the same frames read by the path that does not learn.
  enum Phase { MeanFace, UserShape, UserFace, kPhases };
  std::vector<ImageResult> plain, learning, byPhase[kPhases], plainByPhase[kPhases];
  std::vector<ImageResult> sunLit, sunCalibrated, sunUncalibrated;  // every frame; after sunPairs pairs, both ways
  std::vector<double> sunPitches;                                   // per subject, at the end of its stream
  const geo::SpaInput site = geo::spaTestVector();                  // Golden, Colorado: the sun at ~39.9° elevation
  auto sunPosition = geo::solarPosition(site, geo::SolarAlgorithm::Fast);
  if (!sunPosition) {
    std::fprintf(stderr, "facelight-eval --daemon: %s\n", sunPosition.error().message.c_str());
    return 1;
  }
  datasets::ProgressBar bar("daemon front path", ds.imageCount());
  std::size_t done = 0;
  for (std::size_t s = 0; s < ds.subjects.size(); ++s) {
    const auto& subj = ds.subjects[s];
    const light::FaceModel& model = ev.modelForSubject(s, st.modelScale);
    daemon::FrontPathSettings fs;
    fs.inputGamma = 1.0;
    fs.tracker.detectEvery = st.detectEvery;
    // The orientations are the flashes' (each frame's puts the sun on its flash), not a motion of the unit: the scene
    // policy would read their jumps as turning and change the detection cadence. The study keeps the stated cadence.
    fs.scenePolicy.enabled = false;
    fs.user.learnShape = st.userShapeFrames > 0;
    fs.user.shapeFrames = std::max(1, st.userShapeFrames);
    fs.user.faceFrames = st.userFaceFrames;
    daemon::FrontPathSettings off = fs;
    off.user.enabled = false;
    auto learner = daemon::FrontPath::create(*landmarks, model, fs);
    auto reader = daemon::FrontPath::create(*landmarks, model, off);
    auto sunPath = daemon::FrontPath::create(*landmarks, model, fs);
    if (!learner || !reader || !sunPath) {
      std::fprintf(stderr, "facelight-eval --daemon: %s\n",
                   (!learner  ? learner.error()
                    : !reader ? reader.error()
                              : sunPath.error())
                       .message.c_str());
      return 1;
    }
    std::uint32_t seq = 0;
    for (std::size_t i : ev.userOrder(s)) {
      bar.update(++done);
      const datasets::YaleImage& yi = subj.images[i];
      std::string err;
      const datasets::GrayImage* img = ev.image(yi.file, &err);
      if (!img) continue;  // unreadable images are reported by the main evaluation
      const cv::Mat crop(img->height, img->width, CV_8U, const_cast<std::uint8_t*>(img->pixels.data()));
      auto frame = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
      if (!frame) continue;
      const ImageView view{frame->data, frame->cols, frame->rows, frame->step[0], PixelFormat::Gray8};
      const Timestamp stamp{std::chrono::milliseconds(33 * static_cast<std::int64_t>(seq))};
      const Phase phase = (*learner)->user().stage() == daemon::UserLearner::Stage::Learnt ? UserFace
                          : (*learner)->user().stage() == daemon::UserLearner::Stage::Face ? UserShape
                                                                                           : MeanFace;
      auto read = [&](daemon::FrontPath& p, const std::optional<geo::DeviceOrientation>& orientation,
                      const std::optional<geo::SpaInput>& at) {
        ImageResult r;
        r.subject = subj.name;
        r.file = yi.file.filename().string();
        r.truth = yi.lightDirection();
        r.trueOffAxis_deg = radToDeg(angleBetween(r.truth, Vec3(0, 0, -1)));
        const double t0 = threadCpuMs();
        const daemon::FrontResult fr = p.process(view, stamp, seq, orientation, at);
        r.ms = threadCpuMs() - t0;
        if (!fr.front.valid || fr.front.lights.empty()) {
          r.failed = true;
          r.failure = fr.front.failure;
          r.error_deg = 180;
        } else {
          r.estimate = fr.front.lights.front().direction;
          r.error_deg = radToDeg(angleBetween(r.estimate, r.truth));
        }
        return r;
      };
      const ImageResult a = read(**learner, std::nullopt, std::nullopt), b = read(**reader, std::nullopt, std::nullopt);
      if (st.sunPairs > 0) {
        const bool calibrated = (*sunPath)->sunCalibration().count() >= static_cast<std::size_t>(st.sunPairs);
        const ImageResult c = read(**sunPath, orientationFor(yi.lightDirection(), sunPosition->directionEnu), site);
        sunLit.push_back(c);
        if (calibrated) sunCalibrated.push_back(c), sunUncalibrated.push_back(a);
      }
      learning.push_back(a);
      plain.push_back(b);
      byPhase[phase].push_back(a);
      plainByPhase[phase].push_back(b);
      ++seq;
    }
    if (st.sunPairs > 0) sunPitches.push_back(radToDeg((*sunPath)->sunCalibration().pitch()));
  }
  bar.finish();
  std::string md =
      "Each subject's images as one stream in the fixed user order, crops centred in 640x480 (mid gray), a face model "
      "without its subject; dlib detection every " +
      std::to_string(st.detectEvery) +
      " frames, landmark refit between, weak-perspective pose (gains 0.5 / 0.75); "
      "learning: " +
      (st.userShapeFrames > 0 ? "user shape from " + std::to_string(st.userShapeFrames) + " frames, then "
                              : std::string()) +
      "user face from " + std::to_string(st.userFaceFrames) +
      " frames of distinct light. A lost face counts as a failure (180°).\n\n"
      "| front path | n | failures | median ° | mean ° | p90 ° | CPU ms/frame |\n|---|---|---|---|---|---|---|\n";
  md += row("mean face, every frame", plain);
  md += row("learning, every frame", learning);
  const char* names[kPhases] = {"before the user shape", "while the user face is learnt", "with the learnt user face"};
  for (int p = 0; p < kPhases; ++p) {
    if (byPhase[p].empty()) continue;
    md += row(std::string("learning: frames read ") + names[p], byPhase[p]);
    md += row(std::string("  the same frames, mean face"), plainByPhase[p]);
  }
  if (st.sunPairs > 0) {
    md += row("learning + sun calibration, every frame", sunLit);
    md += row("  frames read after " + std::to_string(st.sunPairs) + " sun pairs", sunCalibrated);
    md += row("  the same frames, learning without the sun", sunUncalibrated);
    std::sort(sunPitches.begin(), sunPitches.end());
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "\nThe sun calibration's pitch at the end of each stream: %.1f° … %.1f° (median %.1f°); the sun "
                  "of the SPA reference case, each frame's orientation the one that puts it on the frame's flash.\n",
                  sunPitches.empty() ? 0.0 : sunPitches.front(), sunPitches.empty() ? 0.0 : sunPitches.back(),
                  sunPitches.empty() ? 0.0 : sunPitches[sunPitches.size() / 2]);
    md += buf;
  }
  std::printf("\n## The daemon's front path (facelightd)\n\n%s", md.c_str());
  if (!jsonFile.empty()) {
    nlohmann::json list = nlohmann::json::array();
    auto add = [&](const std::string& name, const std::vector<ImageResult>& r) {
      const Summary s = summarise(r);
      list.push_back({{"name", name},
                      {"n", s.n},
                      {"failures", s.failures},
                      {"median_deg", s.median},
                      {"mean_deg", s.mean},
                      {"p90_deg", s.p90},
                      {"ms_per_frame", s.msPerFrame}});
    };
    add("daemon: frames read with the learnt user face", byPhase[UserFace]);
    add("daemon: the same frames, mean face", plainByPhase[UserFace]);
    add("daemon: learning, every frame", learning);
    add("daemon: mean face, every frame", plain);
    if (st.sunPairs > 0) {
      add("daemon: frames read after the sun pairs", sunCalibrated);
      add("daemon: the same frames, learning without the sun", sunUncalibrated);
    }
    std::ofstream out(jsonFile);
    out << nlohmann::json{{"estimators", list}}.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "facelight-eval --daemon: cannot write %s\n", jsonFile.c_str());
      return 1;
    }
  }
  if (!reportDir.empty()) {
    std::filesystem::create_directories(reportDir);
    std::ofstream(std::filesystem::path(reportDir) / "daemon.md") << "# The daemon's front path\n\n" << md;
  }
  return 0;
}

}  // namespace facelight::eval
