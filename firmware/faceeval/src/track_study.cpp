// facelight-faceeval track: what detecting only every N-th frame and tracking between costs in landmark error, and
// what it saves in time. facelight-faceeval boxes: the detector-box and mean-landmark constants of pipeline/face.
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "common.hpp"
#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/landmark_template.hpp"
#include "facelight/face/tracker.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "report.hpp"
#include "study.hpp"

namespace facelight::faceeval {
namespace {

constexpr int kFrames = 30;

/// Frame k of the synthetic motion: the padded crop turned by up to ±8° about the frame centre, scaled by ±6 % and
/// moved by up to ±24 px horizontally and ±12 px vertically (a hand-held unit at ~15 fps over two seconds).
cv::Matx23d motion(int k, int w, int h) {
  const double t = 2 * kPi * k / kFrames;
  cv::Mat m =
      cv::getRotationMatrix2D(cv::Point2f(w / 2.0f, h / 2.0f), -8.0 * std::sin(t), 1.0 + 0.06 * std::sin(2 * t));
  m.at<double>(0, 2) += 24 * std::sin(t);
  m.at<double>(1, 2) += 12 * std::sin(2 * t + 0.5);
  return cv::Matx23d(m);
}

// The image rotation of the motion is a rotation of the whole scene about the optical axis: the light turns with it.
Vec3 lightInFrame(const cv::Matx23d& m, const Vec3& l) {
  const double phi = std::atan2(m(1, 0), m(0, 0));
  return Eigen::AngleAxisd(phi, Vec3::UnitZ()) * l;
}

Vec2 apply(const cv::Matx23d& m, const Vec2& p) {
  return {m(0, 0) * p.x() + m(0, 1) * p.y() + m(0, 2), m(1, 0) * p.x() + m(1, 1) * p.y() + m(1, 2)};
}

}  // namespace

int runTrackStudy(const StudyOptions& options, const std::vector<int>& detectEvery) {
  auto loaded = loadSamples(options);
  if (!loaded) {
    std::cerr << loaded.error().message << "\n";
    return 1;
  }
  // The frontal light and the two 50° side lights of every subject.
  std::vector<Sample> seqs;
  for (const Sample& s : loaded->samples)
    if (s.image.elevation_deg == 0 && (s.image.azimuth_deg == 0 || std::abs(s.image.azimuth_deg) == 50))
      seqs.push_back(s);
  auto model = sharedLandmarkModel();
  if (!model) {
    std::cerr << model.error().message << "\n";
    return 1;
  }
  auto det = face::DlibFaceDetector::create(*model, {});
  if (!det) {
    std::cerr << det.error().message << "\n";
    return 1;
  }
  // Each subject's landmarks on its frontal-lit crop: the leave-one-out 3-D template the pose is solved against.
  std::vector<std::vector<Vec2>> frontalLandmarks;
  for (const auto& subject : loaded->dataset.subjects) {
    auto pts = datasets::subjectLandmarks(subject, **det);
    frontalLandmarks.push_back(pts ? *pts : std::vector<Vec2>{});
  }
  // Light estimation on the tracked faces: each subject's face model leaves that subject out (its photometric
  // stereo and the other subjects' mean face, as facelight-eval yaleb does).
  std::vector<std::optional<light::SubjectSurface>> surfaces(loaded->dataset.subjects.size());
  std::map<std::size_t, std::unique_ptr<light::FaceModel>> models;
  auto modelFor = [&](std::size_t subject) -> Result<const light::FaceModel*> {
    if (auto it = models.find(subject); it != models.end()) return it->second.get();
    std::vector<light::SubjectSurface> train;
    std::vector<std::string> names;
    datasets::SubjectLandmarks trainLandmarks;  // registers the mean face, as facelight-eval yaleb's does
    for (std::size_t o = 0; o < surfaces.size(); ++o) {
      if (o == subject) continue;
      if (frontalLandmarks[o].size() == 68) trainLandmarks[loaded->dataset.subjects[o].name] = frontalLandmarks[o];
      if (!surfaces[o]) {
        auto surf = datasets::subjectSurface(loaded->dataset.subjects[o], {});
        if (!surf) return surf.error();
        surfaces[o] = std::move(*surf);
      }
      train.push_back(*surfaces[o]);
      names.push_back(loaded->dataset.subjects[o].name);
    }
    auto built = datasets::meanFaceModel(train, names, "leave-one-out", {}, trainLandmarks);
    if (!built) return built.error();
    auto m = std::make_unique<light::FaceModel>(std::move(*built));
    return models.emplace(subject, std::move(m)).first->second.get();
  };
  struct Acc {
    std::vector<double> err, lightErr, poseLightErr;
    std::vector<double> ms, msWithLight;
    std::size_t lost = 0, frames = 0;
  };
  std::vector<std::pair<std::string, Acc>> accs;
  for (int n : detectEvery)
    for (auto m : {face::TrackMethod::LandmarkRefit, face::TrackMethod::OpticalFlow}) {
      if (n == 1 && m == face::TrackMethod::OpticalFlow) continue;  // N = 1 never tracks
      accs.emplace_back(std::string(n == 1                                  ? "detect"
                                    : m == face::TrackMethod::LandmarkRefit ? "refit"
                                                                            : "flow") +
                            " N=" + std::to_string(n),
                        Acc{});
    }
  Progress progress("faceeval track", seqs.size());
  std::size_t noReference = 0;
  for (const Sample& s : seqs) {
    progress.step();
    cv::Point origin;
    auto frame = paddedFrame(s, options, origin);
    if (!frame) {
      ++noReference;
      continue;
    }
    auto ref = (*det)->detect(viewOf(*frame));
    if (!ref || ref->empty()) {
      ++noReference;
      continue;
    }
    const std::vector<Vec2> truth0 = ref->front().landmarks;
    std::vector<cv::Mat> frames;
    for (int k = 0; k < kFrames; ++k) {
      cv::Mat moved;
      cv::warpAffine(*frame, moved, motion(k, frame->cols, frame->rows), frame->size(), cv::INTER_LINEAR,
                     cv::BORDER_REPLICATE);
      frames.push_back(moved);
    }
    auto faceModel = modelFor(s.subject);
    if (!faceModel) {
      std::cerr << faceModel.error().message << "\n";
      return 1;
    }
    // The tracked detector: the leave-one-out template, head pose by weak perspective with facelight-eval's default
    // gains (yaw 0.5, pitch 0.75). Its similarity (scale, roll, offset) is what the roll-only reading uses.
    std::vector<std::vector<Vec2>> others;
    for (std::size_t o = 0; o < frontalLandmarks.size(); ++o)
      if (o != s.subject && frontalLandmarks[o].size() == 68) others.push_back(frontalLandmarks[o]);
    face::DlibOptions poseOptions;
    poseOptions.model = datasets::landmarkTemplate(others, **faceModel);
    poseOptions.pose = face::HeadPoseOptions{true, 0.5, 0.75};
    auto poseDet = face::DlibFaceDetector::create(*model, poseOptions);
    if (!poseDet) {
      std::cerr << poseDet.error().message << "\n";
      return 1;
    }
    light::ShadingEstimator estimator(**faceModel, {});
    std::size_t a = 0;
    for (int n : detectEvery)
      for (auto m : {face::TrackMethod::LandmarkRefit, face::TrackMethod::OpticalFlow}) {
        if (n == 1 && m == face::TrackMethod::OpticalFlow) continue;
        Acc& acc = accs[a++].second;
        auto tracker = face::FaceTracker::create(**poseDet, face::TrackerOptions{n, m, 8.0});
        if (!tracker) {
          std::cerr << tracker.error().message << "\n";
          return 1;
        }
        for (int k = 0; k < kFrames; ++k) {
          const double t0 = threadCpu_ms();
          auto r = tracker->update(viewOf(frames[static_cast<std::size_t>(k)]));
          acc.ms.push_back(threadCpu_ms() - t0);
          ++acc.frames;
          if (!r || !r->has_value()) {
            ++acc.lost;
            continue;
          }
          const cv::Matx23d mk = motion(k, frame->cols, frame->rows);
          double sum2 = 0;
          for (std::size_t i = 17; i < 68; ++i) sum2 += ((*r)->landmarks[i] - apply(mk, truth0[i])).squaredNorm();
          acc.err.push_back(std::sqrt(sum2 / 51));
          // The light from the tracked face (roll-only pose, facelight-eval's default), timed with the tracking.
          const FaceObservation obs = rollOnly(**r);
          const double t1 = threadCpu_ms();
          const LightEstimate e = estimator.estimate(viewOf(frames[static_cast<std::size_t>(k)]), obs);
          acc.msWithLight.push_back(acc.ms.back() + threadCpu_ms() - t1);
          const Vec3 truthLight = lightInFrame(mk, s.image.lightDirection());
          auto errOf = [&](const LightEstimate& le) {
            return le.valid && !le.lights.empty() ? radToDeg(angleBetween(le.lights.front().direction, truthLight))
                                                  : 180.0;
          };
          acc.lightErr.push_back(errOf(e));
          // The same frame read with the landmarks' (shrunk) head pose and its weak-perspective view (untimed).
          acc.poseLightErr.push_back(errOf(estimator.estimate(viewOf(frames[static_cast<std::size_t>(k)]), **r)));
        }
      }
  }
  progress.done();
  Table t;
  t.header = {"front path",      "frames",
              "lost %",          "landmark err median px",
              "p90 px",          "light err median ° (roll only)",
              "p90 °",           "light err median ° (head pose)",
              "p90 °",           "CPU ms/frame: face",
              "+ light estimate"};
  auto p90of = [](std::vector<double> e) {
    std::sort(e.begin(), e.end());
    return e.empty() ? NAN : e[static_cast<std::size_t>(0.9 * static_cast<double>(e.size() - 1))];
  };
  for (auto& [name, acc] : accs) {
    t.rows.push_back(
        {name, std::to_string(acc.frames),
         fmt(100.0 * static_cast<double>(acc.lost) / static_cast<double>(std::max<std::size_t>(acc.frames, 1))),
         fmt(median(acc.err), 2), fmt(p90of(acc.err), 2), fmt(median(acc.lightErr), 2), fmt(p90of(acc.lightErr), 2),
         fmt(median(acc.poseLightErr), 2), fmt(p90of(acc.poseLightErr), 2), fmt(mean(acc.ms), 2),
         fmt(mean(acc.msWithLight), 2)});
  }
  const std::string md =
      "# Detect every N frames, track between\n\n" + std::to_string(seqs.size() - noReference) + " sequences of " +
      std::to_string(kFrames) +
      " frames (frontal and ±50° side light of each subject; the padded crop turned ±8°, scaled ±6 %, moved ±24/±12 "
      "px). Truth: the landmarks dlib finds on the still frame, carried by the known motion; error over the inner "
      "points 17-67, image pixels (interocular ≈ 97). Light: the shading estimator (defaults) on each tracked frame, "
      "read roll-only and with the landmarks' head pose (weak perspective against the leave-one-out template, yaw "
      "and pitch gains 0.5 / 0.75, the turned head's view), against the flash direction turned with the image, face "
      "model leaving the subject out. CPU "
      "times are per frame with and without the estimate (lost frames: tracking time only). Lost frames count as "
      "lost, not as errors. " +
      std::to_string(noReference) + " sequences had no reference detection and were not run.\n\n" + t.markdown();
  std::cout << md;
  if (options.report) {
    std::error_code ec;
    std::filesystem::create_directories(*options.report, ec);
    if (Status st = writeText(*options.report / "face_tracking.md", md); !st) return 1;
    if (Status st = writeText(*options.report / "face_tracking.csv", t.csv()); !st) return 1;
  }
  return 0;
}

int runBoxes(const StudyOptions& options) {
  auto loaded = loadSamples(options);
  if (!loaded) {
    std::cerr << loaded.error().message << "\n";
    return 1;
  }
  for (const char* name : {"haar/none", "dlib/none"}) {
    auto combo = parseCombo(name);
    auto det = makeDetector(*combo);
    if (!det) {
      std::cerr << det.error().message << "\n";
      return 1;
    }
    std::array<double, 4> box{};
    std::vector<Vec2> lm(68, Vec2::Zero());
    std::size_t n = 0;
    for (const Sample& s : loaded->samples) {
      if (!s.frontal) continue;
      cv::Point origin;
      auto frame = paddedFrame(s, options, origin);
      if (!frame) continue;
      auto faces = (*det)->detect(viewOf(*frame));
      if (!faces || faces->size() != 1) continue;  // only unambiguous detections
      const FaceObservation& f = faces->front();
      box[0] += f.box.x - origin.x;
      box[1] += f.box.y - origin.y;
      box[2] += f.box.width;
      box[3] += f.box.height;
      if (f.landmarks.size() == 68)
        for (std::size_t i = 0; i < 68; ++i) lm[i] += f.landmarks[i] - Vec2(origin.x, origin.y);
      ++n;
    }
    if (n == 0) continue;
    const double k = 1.0 / static_cast<double>(n);
    std::cout << name << ": " << n << " frontal-lit crops; mean box in crop pixels {" << fmt(box[0] * k) << ", "
              << fmt(box[1] * k) << ", " << fmt(box[2] * k) << ", " << fmt(box[3] * k) << "}\n";
    if (std::string(name) == "dlib/none") {
      std::cout << "mean landmarks (crop pixels):\n";
      for (std::size_t i = 0; i < 68; ++i)
        std::cout << "{" << fmt(lm[i].x() * k) << ", " << fmt(lm[i].y() * k) << "}," << ((i % 4 == 3) ? "\n" : " ");
    }
  }
  return 0;
}

}  // namespace facelight::faceeval
