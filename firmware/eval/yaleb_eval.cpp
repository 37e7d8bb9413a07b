#include "yaleb_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "facelight/datasets/landmark_template.hpp"
#include "facelight/datasets/pgm.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/face/image_convert.hpp"

namespace facelight::eval {

Summary summarise(const std::vector<ImageResult>& r, double minOff, double maxOff) {
  Summary s;
  std::vector<double> err;
  double ms = 0;
  for (const auto& i : r) {
    if (i.trueOffAxis_deg < minOff || i.trueOffAxis_deg >= maxOff) continue;
    ++s.n;
    ms += i.ms;
    if (i.failed) {
      ++s.failures;
      err.push_back(180.0);  // a failure counts as the worst possible answer, never dropped
      continue;
    }
    err.push_back(i.error_deg);
  }
  if (err.empty()) return s;
  std::sort(err.begin(), err.end());
  auto q = [&](double p) {
    const double pos = p * static_cast<double>(err.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(err.size() - 1, lo + 1);
    return err[lo] + (pos - static_cast<double>(lo)) * (err[hi] - err[lo]);
  };
  s.median = q(0.5);
  s.p90 = q(0.9);
  s.mean = std::accumulate(err.begin(), err.end(), 0.0) / static_cast<double>(err.size());
  s.msPerFrame = ms / static_cast<double>(s.n);
  return s;
}

Result<YaleEvaluation> YaleEvaluation::prepare(const datasets::YaleDataset& ds, int folds,
                                               const datasets::FaceModelBuildSettings& build) {
  YaleEvaluation ev;
  ev.ds_ = ds;
  ev.build_ = build;
  const std::size_t ns = ds.subjects.size();
  if (ns < 2) return makeError(ds.root.string() + ": leave-subjects-out needs at least two subjects");
  const std::size_t k = folds <= 0 ? ns : std::min<std::size_t>(static_cast<std::size_t>(folds), ns);
  datasets::ProgressBar bar("photometric stereo", ns);
  for (std::size_t s = 0; s < ns; ++s) {
    auto surf = datasets::subjectSurface(ds.subjects[s], build.stereo);
    if (!surf) return surf.error();
    ev.surfaces_.push_back(std::move(*surf));
    ev.foldOf_.push_back(s % k);
    bar.update(s + 1);
  }
  bar.finish();
  for (std::size_t f = 0; f < k; ++f) {
    std::string held;
    for (std::size_t s = 0; s < ns; ++s)
      if (ev.foldOf_[s] == f) held += (held.empty() ? "" : ",") + ds.subjects[s].name;
    ev.foldText_.push_back("fold " + std::to_string(f) + ": model without {" + held + "}");
  }
  return ev;
}

Status YaleEvaluation::prepareDetection() {
  auto lm = face::DlibLandmarkModel::load();
  if (!lm) return lm.error();
  landmarkModel_ = *lm;
  auto dlib = face::DlibFaceDetector::create(landmarkModel_);
  if (!dlib) return dlib.error();
  landmarks_.clear();
  for (const auto& s : ds_.subjects) {
    auto pts = datasets::subjectLandmarks(s, **dlib);
    landmarks_.push_back(pts ? *pts : std::vector<Vec2>{});
  }
  return {};
}

std::size_t YaleEvaluation::imageCount() const { return ds_.imageCount(); }

const light::FaceModel& YaleEvaluation::modelFor(std::size_t fold, double scale) const {
  auto& slot = models_[{fold, scale}];
  if (!slot) {
    std::vector<light::SubjectSurface> train;
    std::vector<std::string> names;
    for (std::size_t s = 0; s < surfaces_.size(); ++s)
      if (foldOf_[s] != fold) train.push_back(surfaces_[s]), names.push_back(ds_.subjects[s].name);
    auto b = build_;
    b.scale = scale;
    slot = std::make_unique<light::FaceModel>(datasets::meanFaceModel(train, names, ds_.root.filename().string(), b));
  }
  return *slot;
}

ConfigResult YaleEvaluation::run(const EstimatorConfig& config,
                                 const std::function<void(std::size_t, std::size_t)>& progress,
                                 const DetectSettings* detect) const {
  ConfigResult out;
  out.config = config;
  const std::size_t total = imageCount();
  std::size_t done = 0;
  using Clock = std::chrono::steady_clock;
  for (std::size_t s = 0; s < ds_.subjects.size(); ++s) {
    const auto& subj = ds_.subjects[s];
    const auto& model = modelFor(foldOf_[s], config.modelScale);
    auto estimator = config.make(model);
    // --align detect: this fold's detectors, with the landmark template of its training subjects only.
    std::vector<std::unique_ptr<face::DlibFaceDetector>> detectors;
    if (detect && landmarkModel_) {
      std::vector<std::vector<Vec2>> train;
      for (std::size_t o = 0; o < ds_.subjects.size(); ++o)
        if (foldOf_[o] != foldOf_[s] && landmarks_[o].size() == 68) train.push_back(landmarks_[o]);
      for (const auto& stage : detect->stages) {
        face::DlibOptions opt;
        opt.preprocess = stage.preprocess;
        opt.adjustThreshold = stage.adjustThreshold;
        if (detect->headPose) opt.model = datasets::landmarkTemplate(train, model);
        auto d = face::DlibFaceDetector::create(landmarkModel_, opt);
        if (d) detectors.push_back(std::move(*d));
      }
    }
    for (const auto& yi : subj.images) {
      ImageResult r;
      r.subject = subj.name;
      r.file = yi.file.filename().string();
      const Vec3 truth = yi.lightDirection();
      r.truth = truth;
      r.trueOffAxis_deg = radToDeg(angleBetween(truth, Vec3(0, 0, -1)));
      auto cached = imageCache_.find(yi.file.string());
      if (cached == imageCache_.end()) {
        auto read = datasets::readPgm(yi.file);
        if (!read) {
          r.failed = true;
          r.failure = read.error().message;
          out.images.push_back(r);
          if (progress) progress(++done, total);
          continue;
        }
        cached = imageCache_.emplace(yi.file.string(), std::move(*read)).first;
      }
      const datasets::GrayImage& img = cached->second;
      FaceObservation obs = light::alignedCropObservation();
      cv::Mat padded;
      ImageView frame = img.view();
      if (detect) {
        const cv::Mat crop(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.pixels.data()));
        auto p = face::padIntoFrame(crop, detect->frameWidth, detect->frameHeight,
                                    detect->replicateBorder ? face::PadMode::Replicate : face::PadMode::MidGray);
        if (p) padded = *p;
        frame = ImageView{padded.data, padded.cols, padded.rows, padded.step[0], PixelFormat::Gray8};
        const auto td = Clock::now();
        r.detected = false;
        for (auto& d : detectors) {
          auto faces = d->detect(frame);
          if (faces && !faces->empty()) {
            obs = faces->front();
            if (!detect->headPose) obs.R_cam_head = Quat(Eigen::AngleAxisd(obs.roll, Vec3::UnitZ()));
            r.detected = true;
            r.detector = d->name();
            break;
          }
        }
        r.detectMs = std::chrono::duration<double, std::milli>(Clock::now() - td).count();
        if (!r.detected) {
          r.failed = true;
          r.failure = "no face found";
          out.images.push_back(std::move(r));
          if (progress) progress(++done, total);
          continue;
        }
      }
      const auto t0 = Clock::now();
      const LightEstimate e = estimator->estimate(frame, obs);
      r.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      for (const auto& t : e.timings) r.stageMs[t.stage] += t.ms;
      if (!e.valid || e.lights.empty()) {
        r.failed = true;
        r.failure = e.valid ? "no light (overcast)" : e.failure;
      } else {
        r.estimate = e.lights.front().direction;
        r.error_deg = radToDeg(angleBetween(r.estimate, truth));
      }
      out.images.push_back(std::move(r));
      if (progress) progress(++done, total);
    }
  }
  return out;
}

}  // namespace facelight::eval
