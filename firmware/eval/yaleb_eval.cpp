#include "yaleb_eval.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "facelight/datasets/landmark_template.hpp"
#include "facelight/datasets/pgm.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/face/pose.hpp"
#include "facelight/face/user_shape.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/shape_warp.hpp"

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
                                               const datasets::FaceModelBuildSettings& build, LightSplit split) {
  YaleEvaluation ev;
  ev.ds_ = ds;
  ev.build_ = build;
  const std::size_t ns = ds.subjects.size();
  if (ns < 2) return makeError(ds.root.string() + ": leave-subjects-out needs at least two subjects");
  const std::size_t k = folds <= 0 ? ns : std::min<std::size_t>(static_cast<std::size_t>(folds), ns);
  ev.split_ = split;
  const bool lightsOut = split != LightSplit::None;
  const int halves = lightsOut ? 2 : 1;
  if (lightsOut) {
    // Every flash direction of the dataset, by elevation then azimuth, alternately in the two halves: each half
    // spans the same range of directions, and its lights lie between the other's.
    std::vector<std::pair<double, double>> dirs;  // (elevation, azimuth)
    for (const auto& subj : ds.subjects)
      for (const auto& yi : subj.images) dirs.emplace_back(yi.elevation_deg, yi.azimuth_deg);
    std::sort(dirs.begin(), dirs.end());
    dirs.erase(std::unique(dirs.begin(), dirs.end()), dirs.end());
    for (std::size_t i = 0; i < dirs.size(); ++i)
      ev.lightHalf_[{dirs[i].second, dirs[i].first}] = static_cast<int>(i % 2);
  }
  ev.surfaces_.resize(static_cast<std::size_t>(halves));
  datasets::ProgressBar bar(lightsOut ? "photometric stereo, each half of the lights" : "photometric stereo", ns);
  for (std::size_t s = 0; s < ns; ++s) {
    for (int h = 0; h < halves; ++h) {
      datasets::YaleSubject part = ds.subjects[s];
      if (lightsOut) std::erase_if(part.images, [&](const datasets::YaleImage& yi) { return ev.lightHalf(yi) != h; });
      auto surf = datasets::subjectSurface(part, build.stereo);
      if (!surf)
        return makeError(lightsOut ? surf.error().message + " (the lights' half " + std::to_string(h) + ")"
                                   : surf.error().message);
      ev.surfaces_[static_cast<std::size_t>(h)].push_back(std::move(*surf));
    }
    ev.foldOf_.push_back(s % k);
    bar.update(s + 1);
  }
  bar.finish();
  if (build.registerLandmarks) {
    if (auto st = ev.prepareLandmarks(); !st)
      return makeError("the model's landmark registration: " + st.error().message +
                       " (--set model_register=0 builds it unregistered)");
  }
  ev.describeFolds();
  return ev;
}

void YaleEvaluation::describeFolds() {
  foldText_.clear();
  const std::size_t k = foldOf_.empty() ? 0 : *std::max_element(foldOf_.begin(), foldOf_.end()) + 1;
  for (std::size_t f = 0; f < k; ++f) {
    std::string held;
    for (std::size_t s = 0; s < foldOf_.size(); ++s)
      if (foldOf_[s] == f) held += (held.empty() ? "" : ",") + ds_.subjects[s].name;
    foldText_.push_back("fold " + std::to_string(f) + ": model without {" + held + "}");
  }
}

bool YaleEvaluation::leaveOneOut() const {
  return std::set<std::size_t>(foldOf_.begin(), foldOf_.end()).size() == foldOf_.size();
}

Status YaleEvaluation::setFolds(std::vector<std::size_t> foldOf) {
  if (external_) return makeError("one model built elsewhere reads every subject: there are no folds to set");
  if (foldOf.size() != ds_.subjects.size())
    return makeError("folds: " + std::to_string(foldOf.size()) + " entries for " + std::to_string(ds_.subjects.size()) +
                     " subjects");
  const std::size_t k = foldOf.empty() ? 0 : *std::max_element(foldOf.begin(), foldOf.end()) + 1;
  for (std::size_t f = 0; f < k; ++f)
    if (std::find(foldOf.begin(), foldOf.end(), f) == foldOf.end())
      return makeError("folds: fold " + std::to_string(f) + " holds no subject");
  if (k < 2) return makeError("folds: leave-subjects-out needs at least two folds");
  foldOf_ = std::move(foldOf);
  {
    Lock lock(locks_->models);
    models_.clear();
  }
  describeFolds();
  return {};
}

std::string YaleEvaluation::subjectsInModel(const datasets::YaleDataset& ds, const light::FaceModel& model) {
  std::string shared;
  const std::string& p = model.provenance;
  const auto edge = [](char c) { return !(std::isalnum(static_cast<unsigned char>(c)) || c == '_'); };
  for (const auto& subj : ds.subjects) {
    // A whole name in the provenance's list ("... subjects (yaleB01,yaleB02,...)"), not a prefix of a longer one.
    for (std::size_t at = p.find(subj.name); at != std::string::npos; at = p.find(subj.name, at + 1)) {
      const std::size_t end = at + subj.name.size();
      if ((at == 0 || edge(p[at - 1])) && (end == p.size() || edge(p[end]))) {
        shared += (shared.empty() ? "" : ",") + subj.name;
        break;
      }
    }
  }
  return shared;
}

Result<YaleEvaluation> YaleEvaluation::prepareWithModel(const datasets::YaleDataset& ds, light::FaceModel model) {
  if (ds.subjects.empty()) return makeError(ds.root.string() + ": no subjects");
  if (const std::string shared = subjectsInModel(ds, model); !shared.empty())
    return makeError("the face model was built with " + shared + " of " + ds.root.string() +
                     ": its own subjects are not held out (--model folds builds a model without each subject)");
  YaleEvaluation ev;
  ev.ds_ = ds;
  ev.foldOf_.assign(ds.subjects.size(), 0);
  ev.foldText_.push_back("one model for every subject: " + model.provenance);
  ev.external_ = std::make_unique<light::FaceModel>(std::move(model));
  return ev;
}

Status YaleEvaluation::prepareLandmarks() {
  if (landmarkModel_) return {};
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
  cropLandmarker_ = std::move(*dlib);
  return {};
}

const std::vector<Vec2>& YaleEvaluation::cropLandmarks(const datasets::YaleImage& yi) const {
  const std::string key = yi.file.string();
  Lock lock(locks_->landmarks);  // held while fitting: one landmarker, and the fit is cached for every later run
  if (auto it = cropLandmarks_.find(key); it != cropLandmarks_.end()) return it->second;
  std::vector<Vec2> pts;
  if (const datasets::GrayImage* img = image(yi.file, nullptr); img && cropLandmarker_) {
    auto obs = cropLandmarker_->fitLandmarks(img->view(), face::kDlibBoxInModel);
    if (obs && obs->landmarks.size() == 68) pts = obs->landmarks;
  }
  return cropLandmarks_.emplace(key, std::move(pts)).first->second;
}

std::vector<std::vector<Vec2>> YaleEvaluation::trainingLandmarks(
    std::size_t s, const std::vector<std::vector<Vec2>>& perSubject) const {
  std::vector<std::vector<Vec2>> out;
  for (std::size_t o = 0; o < ds_.subjects.size() && o < perSubject.size(); ++o)
    if (foldOf_[o] != foldOf_[s] && perSubject[o].size() == 68) out.push_back(perSubject[o]);
  return out;
}

face::LandmarkTemplate YaleEvaluation::foldTemplate(std::size_t s, const std::vector<std::vector<Vec2>>& perSubject,
                                                    const light::FaceModel& model) const {
  if (external_) {
    if (model.landmarks.size() != 68) return {};
    return datasets::templateInCropFrame(model.landmarks, model);
  }
  const std::vector<std::vector<Vec2>> train = trainingLandmarks(s, perSubject);
  if (train.empty()) return {};
  return datasets::landmarkTemplate(train, model);
}

std::vector<std::size_t> YaleEvaluation::userOrder(std::size_t s) const {
  std::vector<std::size_t> order(ds_.subjects[s].images.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937 rng(static_cast<std::uint32_t>(1000 + s));  // a fixed shuffle: the same frames on every run
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

std::vector<std::size_t> YaleEvaluation::userFaceFrames(std::size_t s, std::size_t skip, int frames) const {
  const std::vector<std::size_t> order = userOrder(s);
  const std::size_t half = order.size() / 2;
  const bool firstHalf = std::find(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(half), skip) !=
                         order.begin() + static_cast<std::ptrdiff_t>(half);
  // The other half of the fixed order: two user faces per subject, never one learnt from the image it reads.
  const std::size_t from = firstHalf ? half : 0, to = firstHalf ? order.size() : half;
  std::vector<std::size_t> out;
  for (std::size_t j = from; j < to && static_cast<int>(out.size()) < frames; ++j) out.push_back(order[j]);
  return out;
}

Result<light::UserFace> YaleEvaluation::learnUserFace(std::size_t s, std::size_t skip, const UserFaceSettings& u,
                                                      light::ShadingEstimator& shading,
                                                      const FaceObservation& obs) const {
  const auto& imgs = ds_.subjects[s].images;
  std::vector<const datasets::GrayImage*> frames;
  for (std::size_t i : userFaceFrames(s, skip, u.frames))
    if (const datasets::GrayImage* img = image(imgs[i].file, nullptr)) frames.push_back(img);
  light::PrepareSettings prep = shading.settings().prepare;
  prep.sampleStride = 1;
  light::UserFaceSettings solve = u.solve;  // the shading fit's own terminator and saturation
  solve.terminatorOffset = shading.settings().terminatorOffset;
  solve.saturatedAt = shading.settings().saturatedAt;
  light::UserFace face;
  if (Status ok = shading.setUserFace(face); !ok) return ok.error();
  for (int it = 0; it < u.iterations; ++it) {
    std::vector<light::UserFaceFrame> calib;
    for (const datasets::GrayImage* img : frames) {
      const LightEstimate e = shading.estimate(img->view(), obs);
      if (!e.valid || e.lights.empty()) continue;  // a black or unlit frame teaches nothing
      auto samples = light::prepareFaceSamples(img->view(), obs, shading.model(), prep,
                                               shading.userShape().empty() ? nullptr : &shading.userShape());
      if (!samples) return samples.error();
      auto f = light::userFaceFrame(e, obs, std::move(*samples));
      if (f) calib.push_back(std::move(*f));
    }
    if (calib.empty()) return Error{"no frame of the user had a light"};
    auto solved = light::solveUserFace(shading.model(), face, calib,
                                       shading.settings().castShadows ? &shading.horizon() : nullptr, solve);
    if (!solved) return solved.error();
    face = std::move(*solved);
    if (Status ok = shading.setUserFace(face); !ok) return ok.error();
  }
  return face;
}

std::vector<Vec2> YaleEvaluation::userLandmarks(std::size_t s, std::size_t skip, int frames) const {
  const auto& imgs = ds_.subjects[s].images;
  const std::vector<std::size_t> order = userOrder(s);
  // The unit's accumulator, fed the crops' landmarks (the crop frame: scale 1, roll 0, upright).
  face::UserShape user({frames, frames, 90.0});
  for (std::size_t i : order) {
    if (user.frames() == frames) break;
    if (i == skip) continue;
    FaceObservation f;
    f.landmarks = cropLandmarks(imgs[i]);
    user.add(f);  // a crop whose fit failed is not kept
  }
  return user.shape().value_or(std::vector<Vec2>{});
}

std::size_t YaleEvaluation::imageCount() const { return ds_.imageCount(); }

int YaleEvaluation::lightHalf(const datasets::YaleImage& yi) const {
  const auto it = lightHalf_.find({yi.azimuth_deg, yi.elevation_deg});
  return it == lightHalf_.end() ? 0 : it->second;
}

const light::FaceModel& YaleEvaluation::modelFor(std::size_t fold, double scale, int half) const {
  if (external_ && scale == external_->scale) return *external_;
  Lock lock(locks_->models);
  auto it = models_.find({fold, scale, half});
  if (it == models_.end()) it = models_.emplace(ModelKey{fold, scale, half}, buildModel(fold, scale, half)).first;
  return *it->second;
}

namespace {
/// f(0) … f(n − 1), `threads` at once (the calling thread among them), each index once.
template <class F>
void parallelFor(std::size_t n, int threads, F&& f) {
  std::atomic<std::size_t> next{0};
  auto work = [&]() {
    for (std::size_t i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < std::min(n, static_cast<std::size_t>(std::max(1, threads))); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}
}  // namespace

void YaleEvaluation::buildModels(const std::vector<ModelKey>& keys) const {
  std::vector<ModelKey> missing;
  {
    Lock lock(locks_->models);
    for (const ModelKey& k : keys)
      if (!models_.count(k) && std::find(missing.begin(), missing.end(), k) == missing.end()) missing.push_back(k);
  }
  std::vector<std::unique_ptr<light::FaceModel>> built(missing.size());
  parallelFor(missing.size(), threads_, [&](std::size_t i) {
    built[i] = buildModel(std::get<0>(missing[i]), std::get<1>(missing[i]), std::get<2>(missing[i]));
  });
  Lock lock(locks_->models);
  for (std::size_t i = 0; i < missing.size(); ++i) models_.try_emplace(missing[i], std::move(built[i]));
}

std::unique_ptr<light::FaceModel> YaleEvaluation::buildModel(std::size_t fold, double scale, int half) const {
  if (external_) return std::make_unique<light::FaceModel>(light::resampleFaceModel(*external_, scale));
  const auto& surfaces = surfaces_[static_cast<std::size_t>(half)];
  std::vector<light::SubjectSurface> train;
  std::vector<std::string> names;
  datasets::SubjectLandmarks trainLandmarks;
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    if (foldOf_[s] == fold) continue;
    train.push_back(surfaces[s]);
    names.push_back(ds_.subjects[s].name);
    if (s < landmarks_.size() && landmarks_[s].size() == 68) trainLandmarks[names.back()] = landmarks_[s];
  }
  auto b = build_;
  b.scale = scale;
  auto built = datasets::meanFaceModel(train, names, ds_.root.filename().string(), b, trainLandmarks);
  // prepare() measured the landmarks (68 points each) before any model is built: registration cannot fail here
  // but for a singular spline, which dlib's 68 points never give; fall back to the unregistered mean then.
  if (!built) {
    std::fprintf(stderr, "facelight-eval: fold %zu: %s; its model is averaged unregistered\n", fold,
                 built.error().message.c_str());
    b.registerLandmarks = false;
    built = datasets::meanFaceModel(train, names, ds_.root.filename().string(), b);
  }
  auto slot = std::make_unique<light::FaceModel>(std::move(*built));
  // The landmark template in the model's frame (the user shape warps from it), as facelight-facemodel stores it.
  std::vector<std::vector<Vec2>> per;
  for (const auto& [name, pts] : trainLandmarks) per.push_back(pts);
  if (!per.empty()) slot->landmarks = datasets::templateInModelFrame(datasets::landmarkTemplate(per, *slot), *slot);
  return slot;
}

namespace {

/// The detector options of one stage: its pre-processing and threshold, the settings' similarity weights.
face::DlibOptions detectOptions(const DetectSettings& detect, const DetectSettings::Stage& stage) {
  face::DlibOptions opt;
  opt.preprocess = stage.preprocess;
  opt.adjustThreshold = stage.adjustThreshold;
  opt.similarity = detect.similarity;
  opt.refineLandmarks = detect.refineLandmarks;
  opt.jitterBoxes = detect.jitterBoxes;
  opt.jitterFraction = detect.jitterFraction;
  opt.pose = detect.pose;
  return opt;
}

// The image centred in the detect frame; an image as large as the frame or larger (a whole camera frame rather
// than a crop) is padded only where it is smaller.
Result<cv::Mat> padded(const datasets::GrayImage& img, const DetectSettings& detect) {
  const cv::Mat crop(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.pixels.data()));
  return face::padIntoFrame(crop, std::max(detect.frameWidth, img.width), std::max(detect.frameHeight, img.height),
                            detect.replicateBorder ? face::PadMode::Replicate : face::PadMode::MidGray);
}

// Where padded() put the image's top-left pixel.
Vec2 paddedOrigin(const datasets::GrayImage& img, const DetectSettings& detect) {
  return Vec2((std::max(detect.frameWidth, img.width) - img.width) / 2,
              (std::max(detect.frameHeight, img.height) - img.height) / 2);
}

}  // namespace

const datasets::GrayImage* YaleEvaluation::image(const std::filesystem::path& file, std::string* error) const {
  Lock lock(locks_->images);
  auto cached = imageCache_.find(file.string());
  if (cached == imageCache_.end()) {
    auto read = datasets::readPgm(file);
    if (!read) {
      if (error) *error = read.error().message;
      return nullptr;
    }
    cached = imageCache_.emplace(file.string(), std::move(*read)).first;
  }
  return &cached->second;
}

const std::vector<std::vector<Vec2>>& YaleEvaluation::detectedFrontalLandmarks(const DetectSettings& detect) const {
  // What the landmarks depend on: the frame, the border, refinement, jitter, the stages' pre-processing and
  // thresholds (refinement's box also depends on the weights, the same for every key here in one process).
  std::string key = std::to_string(detect.frameWidth) + "x" + std::to_string(detect.frameHeight) +
                    (detect.replicateBorder ? "r" : "g") + (detect.refineLandmarks ? "+refine" : "") + "+jitter" +
                    std::to_string(detect.jitterBoxes) + "@" + std::to_string(detect.jitterFraction);
  for (const auto& st : detect.stages) key += "|" + st.preprocess.name() + "@" + std::to_string(st.adjustThreshold);
  Lock lock(locks_->detected);
  auto& slot = detectedFrontal_[key];
  if (!slot.empty() || !landmarkModel_) return slot;
  std::vector<std::unique_ptr<face::DlibFaceDetector>> detectors;
  for (const auto& stage : detect.stages) {
    face::DlibOptions opt = detectOptions(detect, stage);  // generic template: only the raw landmarks are kept
    auto d = face::DlibFaceDetector::create(landmarkModel_, opt);
    if (d) detectors.push_back(std::move(*d));
  }
  slot.assign(ds_.subjects.size(), {});
  for (std::size_t s = 0; s < ds_.subjects.size(); ++s) {
    const datasets::YaleImage* it = datasets::mostFrontalLit(ds_.subjects[s]);
    if (it == nullptr) continue;
    const datasets::GrayImage* img = image(it->file, nullptr);
    if (!img) continue;
    auto frame = padded(*img, detect);
    if (!frame) continue;
    const Vec2 origin = paddedOrigin(*img, detect);
    const ImageView view{frame->data, frame->cols, frame->rows, frame->step[0], PixelFormat::Gray8};
    for (auto& d : detectors) {
      auto faces = d->detect(view);
      if (faces && !faces->empty() && faces->front().landmarks.size() == 68) {
        for (const Vec2& q : faces->front().landmarks) slot[s].push_back(q - origin);
        break;
      }
    }
  }
  return slot;
}

ConfigResult YaleEvaluation::run(const EstimatorConfig& config,
                                 const std::function<void(std::size_t, std::size_t)>& progress,
                                 const DetectSettings* detect, const UserShapeSettings* userShape,
                                 const UserFaceSettings* userFace) const {
  ConfigResult out;
  out.config = config;
  const std::size_t total = imageCount();
  using Clock = std::chrono::steady_clock;
  std::size_t done = 0;
  Mutex progressMutex;
  auto tick = [&]() {
    Lock lock(progressMutex);
    ++done;
    if (progress) progress(done, total);
  };
  // The folds' models first, as many at once as there are threads (the nested direction map builds 9 a run).
  if (!(external_ && config.modelScale == external_->scale)) {
    std::vector<ModelKey> keys;
    for (std::size_t s = 0; s < ds_.subjects.size(); ++s) {
      keys.push_back({foldOf_[s], config.modelScale, 0});
      if (split_ != LightSplit::None) keys.push_back({foldOf_[s], config.modelScale, 1});
    }
    buildModels(keys);
  }
  // Then the subjects, threads_ at once: each subject's readers, shapes and user faces are its own; the caches the
  // subjects share (images, crop landmarks, models) are locked. Its results go to its own slot, read in order.
  std::vector<std::vector<ImageResult>> perSubject(ds_.subjects.size());
  parallelFor(ds_.subjects.size(), threads_, [&](std::size_t s) {
    std::vector<ImageResult>& mine = perSubject[s];
    const auto& subj = ds_.subjects[s];
    // One reader per model (the subject's fold's; with leave-lights-out one per half of the lights, an image read
    // by the other half's), made when its first image comes.
    struct UserShapeOf {  // --user-shape: per user-landmark set (a few per subject), its warp and its head rotation
      light::ShapeWarp warp;
      std::optional<Quat> pose;
    };
    struct Reader {
      const light::FaceModel* model = nullptr;
      std::unique_ptr<light::LightEstimator> estimator;
      light::ShadingEstimator* shading = nullptr;  // the user shape is the shading fit's
      std::map<std::vector<double>, UserShapeOf> userShapes;
      face::LandmarkTemplate cropTemplate;  // --user-pose-gain: the fold's training subjects' frontal-crop landmarks
      // --user-face: one estimator per (frame set, user shape, pose), holding its user face and the horizon map of
      // its depth (images of the two halves interleave: switching one estimator's face would rebuild the map).
      std::map<std::vector<double>, std::unique_ptr<light::LightEstimator>> userEstimators;
      // --align detect: this fold's detectors, with the landmark template of its training subjects only.
      std::vector<std::unique_ptr<face::DlibFaceDetector>> detectors;
    };
    std::map<int, Reader> readers;
    auto readerFor = [&](int half) -> Reader& {
      auto [it, made] = readers.try_emplace(half);
      Reader& rd = it->second;
      if (!made) return rd;
      rd.model = &modelFor(foldOf_[s], config.modelScale, half);
      const light::FaceModel& model = *rd.model;
      rd.estimator = config.make(model);
      rd.shading = dynamic_cast<light::ShadingEstimator*>(rd.estimator.get());
      if (userShape && (userShape->yawGain > 0 || userShape->pitchGain > 0))
        rd.cropTemplate = foldTemplate(s, landmarks_, model);
      if (detect && landmarkModel_) {
        const DetectSettings::Template src = detect->templateSource;
        face::LandmarkTemplate tpl;
        if (src == DetectSettings::Template::Generic) {
          // The generic (x, y) lifted with this fold's model depth, so that PnP sees the same depth as the others.
          std::vector<Vec2> g = face::templateXY(face::genericLandmarkTemplate());
          tpl = datasets::landmarkTemplate({g}, model);
        } else {
          tpl = foldTemplate(
              s, src == DetectSettings::Template::DetectedFrontal ? detectedFrontalLandmarks(*detect) : landmarks_,
              model);
        }
        for (const auto& stage : detect->stages) {
          face::DlibOptions opt = detectOptions(*detect, stage);
          opt.model = tpl;
          auto d = face::DlibFaceDetector::create(landmarkModel_, opt);
          if (d) rd.detectors.push_back(std::move(*d));
        }
      }
      return rd;
    };
    for (const auto& yi : subj.images) {
      const int half = split_ == LightSplit::Other ? 1 - lightHalf(yi) : split_ == LightSplit::Same ? lightHalf(yi) : 0;
      Reader& rd = readerFor(half);
      const light::FaceModel& model = *rd.model;
      light::ShadingEstimator* const shading = rd.shading;
      ImageResult r;
      r.subject = subj.name;
      r.file = yi.file.filename().string();
      const Vec3 truth = yi.lightDirection();
      r.truth = truth;
      r.trueOffAxis_deg = radToDeg(angleBetween(truth, Vec3(0, 0, -1)));
      std::string readError;
      const datasets::GrayImage* cachedImage = image(yi.file, &readError);
      if (!cachedImage) {
        r.failed = true;
        r.failure = readError;
        mine.push_back(r);
        tick();
        continue;
      }
      const datasets::GrayImage& img = *cachedImage;
      const bool readAsCrop = !detect || detect->poseOnly || detect->cropAlignment;
      if (readAsCrop && (img.width != model.cropWidth || img.height != model.cropHeight)) {
        // The crop's own alignment is the model's frame: another size is not an aligned crop of this model.
        r.failed = true;
        r.failure = std::to_string(img.width) + "x" + std::to_string(img.height) + " is not the model's " +
                    std::to_string(model.cropWidth) + "x" + std::to_string(model.cropHeight) +
                    " aligned crop (--align detect finds the face in any frame)";
        mine.push_back(std::move(r));
        tick();
        continue;
      }
      FaceObservation obs = light::alignedCropObservation();
      cv::Mat paddedFrame;
      ImageView frame = img.view();
      if (detect) {
        auto p = padded(img, *detect);
        if (p) paddedFrame = *p;
        r.cropOrigin = paddedOrigin(img, *detect);
        r.cropWidth = img.width;
        r.cropHeight = img.height;
        obs.offset = r.cropOrigin;  // the crop's own alignment in the padded frame (what poseOnly keeps)
        frame =
            ImageView{paddedFrame.data, paddedFrame.cols, paddedFrame.rows, paddedFrame.step[0], PixelFormat::Gray8};
        const auto td = Clock::now();
        r.detected = false;
        for (auto& d : rd.detectors) {
          auto faces = d->detect(frame);
          if (faces && !faces->empty()) {
            const FaceObservation& found = faces->front();
            r.foundScale = found.scale;
            r.foundRoll = found.roll;
            r.foundOffset = found.offset;
            r.foundPose = found.R_cam_head;
            if (detect->poseOnly) {
              // obs stays the crop's own alignment; the crop is upright (roll 0), so only the landmarks' yaw and
              // pitch turn the model's normals.
              const face::YawPitchRoll a = face::yawPitchRoll(found.R_cam_head);
              obs.R_cam_head = face::rotationFromYawPitchRoll(a.yaw, a.pitch, 0);
            } else {
              obs = found;
              if (detect->cropAlignment) {
                obs.scale = 1;
                obs.roll = 0;
                obs.offset = r.cropOrigin;
                obs.R_cam_head = Quat::Identity();
                obs.poseFromLandmarks = false;
              }
              if (!detect->headPose) obs = rollOnly(obs);
            }
            r.detected = true;
            r.detector = d->name();
            break;
          }
        }
        r.detectMs = std::chrono::duration<double, std::milli>(Clock::now() - td).count();
        // A missed face fails, except with poseOnly: the crop is known and is read frontal (counted as not detected).
        if (!r.detected && !detect->poseOnly) {
          r.failed = true;
          r.failure = "no face found";
          mine.push_back(std::move(r));
          tick();
          continue;
        }
      }
      light::LightEstimator* active = rd.estimator.get();  // the one that reads this image
      const auto k = static_cast<std::size_t>(&yi - subj.images.data());
      std::vector<double> shapeKey;  // the user shape's landmarks (empty: none)
      if (userShape && userShape->frames > 0 && shading) {
        const std::vector<Vec2> user = userLandmarks(s, k, userShape->frames);
        light::ShapeWarp w;  // too few frames fitted: the model's own grid
        if (!user.empty()) {
          for (const Vec2& p : user) shapeKey.push_back(p.x()), shapeKey.push_back(p.y());
          auto it = rd.userShapes.find(shapeKey);
          if (it == rd.userShapes.end()) {
            UserShapeOf made;
            if (auto warp = light::makeShapeWarp(model, user, userShape->lambda)) made.warp = std::move(*warp);
            if (!rd.cropTemplate.points.empty()) {
              auto pose = face::solveWeakPerspectivePose(user, rd.cropTemplate, userShape->poseWeights.weights68());
              auto shrunk = pose ? face::shrinkHeadPose(pose->R_cam_head, userShape->yawGain, userShape->pitchGain)
                                 : Result<Quat>(pose.error());
              if (shrunk) {  // the crop is upright: its roll stays 0
                const face::YawPitchRoll a = face::yawPitchRoll(*shrunk);
                made.pose = face::rotationFromYawPitchRoll(a.yaw, a.pitch, 0);
              }
            }
            it = rd.userShapes.emplace(shapeKey, std::move(made)).first;
          }
          w = it->second.warp;
          if (it->second.pose) obs.R_cam_head = *it->second.pose;
        }
        shading->setUserShape(std::move(w));
      }
      if (userFace && userFace->frames > 0 && shading) {
        // The frames this image's user face is learnt from (the other half of the subject's fixed order), with the
        // user shape and pose this image reads through.
        std::vector<double> key;
        for (std::size_t i : userFaceFrames(s, k, userFace->frames)) key.push_back(static_cast<double>(i));
        key.insert(key.end(), shapeKey.begin(), shapeKey.end());
        for (double q : obs.R_cam_head.coeffs()) key.push_back(q);
        auto it = rd.userEstimators.find(key);
        if (it == rd.userEstimators.end()) {
          auto own = config.make(model);
          auto* learner = dynamic_cast<light::ShadingEstimator*>(own.get());
          learner->setUserShape(shading->userShape());
          auto learnt = learnUserFace(s, k, *userFace, *learner, obs);
          if (!learnt) {
            std::fprintf(stderr, "facelight-eval: %s: user face: %s; read with the mean face\n", subj.name.c_str(),
                         learnt.error().message.c_str());
            (void)learner->setUserFace({});
          }
          it = rd.userEstimators.emplace(key, std::move(own)).first;
        }
        active = it->second.get();
      }
      const auto t0 = Clock::now();
      LightEstimate e = active->estimate(frame, obs);
      if (config.directionMap && e.valid) {
        const auto tm = Clock::now();
        light::applyDirectionMap(e, *config.directionMap, obs.R_cam_head);
        e.timings.push_back({"map", std::chrono::duration<double, std::milli>(Clock::now() - tm).count()});
      }
      r.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      for (const auto& t : e.timings) r.stageMs[t.stage] += t.ms;
      r.readPose = obs.R_cam_head;
      r.residualRms = e.residualRms;
      if (!e.lights.empty()) {
        r.intensity = e.lights.front().intensity;
        r.spread = e.lights.front().spread;
        r.confidence = e.lights.front().confidence;
      }
      if (!e.valid || e.lights.empty()) {
        r.failed = true;
        r.failure = e.valid ? "no light (overcast)" : e.failure;
      } else {
        r.estimate = e.lights.front().direction;
        r.error_deg = radToDeg(angleBetween(r.estimate, truth));
      }
      mine.push_back(std::move(r));
      tick();
    }
  });
  for (std::vector<ImageResult>& rs : perSubject)
    for (ImageResult& r : rs) out.images.push_back(std::move(r));
  return out;
}

}  // namespace facelight::eval
