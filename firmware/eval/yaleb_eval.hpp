#pragma once
// The Yale B evaluation of the light estimators: leave-subjects-out folds (the face model used for a subject never
// contains that subject), per-image angular error, per-stage time.
#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "facelight/core/sync.hpp"
#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/pgm.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/light/direction_map.hpp"
#include "facelight/light/estimator.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/user_face.hpp"

namespace facelight::eval {

/// Builds an estimator for one fold's model (the model outlives the estimator).
using EstimatorFactory = std::function<std::unique_ptr<light::LightEstimator>(const light::FaceModel&)>;

struct EstimatorConfig {
  std::string name;   ///< "shading", "thesis", "frontal"
  std::string knobs;  ///< "default" or the sweep point, e.g. "stride=4"
  EstimatorFactory make;
  double modelScale = 0.5;
  /// The reported directions mapped by this (light::applyDirectionMap, timed as the stage "map"); null: none.
  std::shared_ptr<const light::DirectionMap> directionMap;
};

/// --align detect: the crop is centred in a padded frame and the project's detector finds and aligns the face.
struct DetectSettings {
  int frameWidth = 640, frameHeight = 480;
  bool replicateBorder = false;  ///< false: mid-gray (128) around the crop
  bool headPose = true;  ///< 3-D pose (`pose`: PnP or weak perspective) against the fold's template; false: roll only
  // The landmark → crop-frame similarity. Measured on yaleb-dev (`--align detect --estimator shading --folds 3`,
  // roll-only pose): the extra median / p90 error over --align crop on the same detected faces, each change in turn.
  /// The template the landmark similarity (and PnP) maps onto.
  enum class Template {
    Generic,          ///< face::genericLandmarkTemplate(): its mean includes every dev subject, so optimistic here
    CropFrontal,      ///< datasets::subjectLandmarks of the training subjects: bare frontal crops, plain image
    DetectedFrontal,  ///< the training subjects' frontal crops through this detect path (padded, stages, found box)
  };
  /// DetectedFrontal is measured the way the test faces are; CropFrontal is off by +1.7 px (y) against them (inner
  /// points: CropFrontal +1.34 / 22.8°, Generic +1.08 / 22.3°).
  Template templateSource = Template::DetectedFrontal;
  /// Landmark weights: no mouth, eyes x2, brows x0.5 (+0.80 / 21.9°) beat the inner points 17-67 with equal weight
  /// (generic template: +1.08 / 22.3° → +0.73 / 21.7°).
  face::SimilarityFit similarity{0.0, 0.5, 1.0, 2.0, 0.0, 0.0};
  bool refineLandmarks = true;  ///< face::DlibOptions::refineLandmarks: +0.80 / 21.9° → +0.78 / 21.1°
  int jitterBoxes = 6;          ///< face::DlibOptions::jitterBoxes (median of 7 fits): → +0.67 / 21.0°
  /// face::DlibOptions::jitterFraction: 0.05 → 0.08 of the box: +0.60 / 20.6°. (A Huber fit, 3 px, instead: +0.75 /
  /// 20.4°, not kept: SimilarityFit::huber_px stays 0.)
  double jitterFraction = 0.08;
  /// Diagnostic: detect (misses still fail) but estimate with the crop's own alignment (scale 1, roll 0, the pasted
  /// origin). Must reproduce --align crop exactly; it does (8.29° = 8.29°), so the frame conventions agree.
  bool cropAlignment = false;
  /// --align crop --pose wp|pnp: the crop's own alignment, the head rotation from the landmarks (R_cam_head only;
  /// the face is sampled through the crop; headPose is not consulted). A face the detector misses is read frontal, as
  /// --align crop reads every face, and counted (ImageResult::detected false, not a failure).
  bool poseOnly = false;
  /// face::DlibOptions::pose: PnP or weak perspective, yaw and pitch gains (face::shrinkHeadPose).
  face::HeadPoseOptions pose;
  /// dlib stages (pre-processing, detector threshold) tried in order until one finds a face; facelight-faceeval
  /// measures each alone.
  struct Stage {
    face::PreprocessOptions preprocess;
    double adjustThreshold = 0;
  };
  std::vector<Stage> stages;
};

struct ImageResult {
  std::string subject, file;
  double trueOffAxis_deg = 0;  ///< angle between the light and the camera axis
  bool failed = false;
  std::string failure;
  double error_deg = 0;
  Vec3 truth{0, 0, -1}, estimate{0, 0, -1};  ///< camera frame
  double ms = 0;
  std::map<std::string, double> stageMs;
  bool detected = true;  ///< --align detect: a face was found (else failed, counted, never dropped)
  std::string detector;  ///< which pre-processing stage found it
  double detectMs = 0;
  /// --align detect: the similarity found (frame = foundScale · Rot(foundRoll) · crop + foundOffset) and where the
  /// crop was pasted. The crop's own alignment, which --align crop uses, is scale 1, roll 0, offset = cropOrigin.
  double foundScale = 1, foundRoll = 0;
  /// --align detect: the head rotation the detector reported (identity for a roll-only detector).
  Quat foundPose = Quat::Identity();
  Vec2 foundOffset{0, 0}, cropOrigin{0, 0};
  int cropWidth = 0, cropHeight = 0;
  /// The head rotation the model was turned by for this image (--pose, --user-pose-gain; identity: frontal).
  Quat readPose = Quat::Identity();
  double intensity = 0;    ///< the estimate's strongest light, relative intensity (0 when failed)
  double residualRms = 0;  ///< the fit's RMS residual, 8-bit levels
  double spread = 0;       ///< the strongest light's claimed 1-σ angular spread, radians (0 when failed)
  double confidence = 0;   ///< and its confidence
};

struct ConfigResult {
  EstimatorConfig config;
  std::vector<ImageResult> images;
};

struct Summary {
  std::size_t n = 0, failures = 0;
  double median = 0, mean = 0, p90 = 0, msPerFrame = 0;
};
[[nodiscard]] Summary summarise(const std::vector<ImageResult>& r, double minOff = -1, double maxOff = 1e9);

/// Angle bins between the light and the camera axis, degrees: [0,20), [20,45), [45,70), [70,90), [90,180].
inline const std::vector<std::pair<double, double>> kOffAxisBins = {{0, 20}, {20, 45}, {45, 70}, {70, 90}, {90, 181}};

/// --user-shape: the user's face shape (light::ShapeWarp) from the median landmarks of `frames` other frames of the
/// same subject — the unit's "first frames of this user"; no light is known. dlib's 68 points on each bare crop
/// (face::kDlibBoxInModel), as the model's template is measured. The frames are a fixed shuffle of the subject's
/// images (the image being read is never one of them).
struct UserShapeSettings {
  int frames = 0;  ///< 0: off (the model's own grid)
  double lambda = 1000;
  /// > 0: also turn the model by the head pose of the user's median landmarks (weak perspective against the fold's
  /// template, shrunk by these gains): the user's typical pitch, measured with less noise than one frame gives.
  double yawGain = 0, pitchGain = 0;
  /// The landmark groups the user pose is fitted on: the jaw's depth carries the pitch, and in the median of
  /// several frames it no longer follows one frame's shadow. Measured (--user-shape 10, yaw gain 0), median / p90:
  /// pitch gain 0.75 with jaw weight 0 / 1 / 2: 6.13 / 12.83, 5.94 / 12.76, 5.85 / 12.68; gain 1 with jaw 1 / 2:
  /// 5.85 / 12.64, 5.82 / 12.41.
  face::SimilarityFit poseWeights{2.0, 0.5, 1.0, 2.0, 0.0, 0.0};
};

/// --user-face: the user's own normals, albedo and depth (light::solveUserFace) from `frames` other frames of the same
/// subject, each read by the shading fit (no light known), alternated `iterations` times. The subject's images are
/// split in two halves of the fixed shuffle (--user-shape's): an image's user face is learnt from the other half's
/// first `frames` (at most 31), so never from the image itself.
struct UserFaceSettings {
  int frames = 0;  ///< 0: off (the model's mean face)
  /// Face steps, each from the lights the current face gives. One: measured on yaleb-dev (--user-shape 10
  /// --user-pose-gain 0 1 --user-face 30, prior 0.5) 5.65° / 11.35°, 0 failures, against 5.77° / 11.50°, 1 with two
  /// and 5.83° / 11.82° with three: the later rounds drift along the ambiguity (the lights re-read through a face bent
  /// to the first lights' errors), they do not mend.
  int iterations = 1;
  light::UserFaceSettings solve;
};

/// How an image's light relates to the lights its face model was built from (YaleEvaluation::prepare).
enum class LightSplit {
  None,   ///< the model from every flash direction (the default protocol)
  Other,  ///< leave-lights-out: the model from the half of the directions that does not hold the image's
  Same,   ///< the control: the model from the half that holds it
};

class YaleEvaluation {
 public:
  /// Solves every subject's photometric stereo once (the slow part), with progress; with build.registerLandmarks,
  /// also every subject's frontal landmarks (prepareLandmarks).
  /// With a light split (not None), also leave-lights-out: the dataset's flash directions are split in two
  /// interleaved halves (sorted by elevation, then azimuth, alternately; the same for every subject) and each
  /// subject's photometric stereo is solved twice, once per half; an image is then read with the model of the other
  /// half (Other: no estimate comes from a face model that saw its light, as the unit's sun is not among Yale B's
  /// flashes) or, the control, of its own half (Same: as few lights in the model, its own among them).
  static Result<YaleEvaluation> prepare(const datasets::YaleDataset& ds, int folds,
                                        const datasets::FaceModelBuildSettings& build,
                                        LightSplit split = LightSplit::None);
  /// Every subject read with one face model built elsewhere (`--model`: faces the model does not hold, e.g. the
  /// shipped assets/face_model.flfm on new faces): no photometric stereo of the data, one fold, the model's own
  /// landmark template for the head pose and the detector. Refused when the model's provenance names a subject of
  /// the data (that would not be held out).
  static Result<YaleEvaluation> prepareWithModel(const datasets::YaleDataset& ds, light::FaceModel model);
  /// The data's subjects the model's provenance names, comma-separated (empty: none, the model holds them out).
  [[nodiscard]] static std::string subjectsInModel(const datasets::YaleDataset& ds, const light::FaceModel& model);
  /// How many subjects run() reads at once, each on its own thread (default 1). The results are the same for any
  /// count and in the same order (subject by subject); only the timings differ: each image's ms is measured on its
  /// own thread while the others run. The folds' models missing when run() starts are built as many at once.
  void setThreads(int n) { threads_ = std::max(1, n); }
  [[nodiscard]] int threads() const { return threads_; }
  /// Runs one estimator configuration over every image, each with its fold's model. Progress: (done, total), called
  /// from one thread at a time.
  [[nodiscard]] ConfigResult run(const EstimatorConfig& config,
                                 const std::function<void(std::size_t, std::size_t)>& progress,
                                 const DetectSettings* detect = nullptr, const UserShapeSettings* userShape = nullptr,
                                 const UserFaceSettings* userFace = nullptr) const;
  /// Loads dlib's landmark model and measures every subject's landmarks on its frontal-lit crop (the folds'
  /// templates and the models' registration). Idempotent.
  [[nodiscard]] Status prepareLandmarks();
  /// prepareLandmarks, for --align detect and the head pose.
  [[nodiscard]] Status prepareDetection() { return prepareLandmarks(); }
  [[nodiscard]] std::size_t imageCount() const;
  [[nodiscard]] const std::vector<std::string>& foldDescriptions() const { return foldText_; }
  /// Subject → fold (a subject is read by the model built without every subject of its fold).
  [[nodiscard]] const std::vector<std::size_t>& folds() const { return foldOf_; }
  /// Every subject alone in its fold (each read by the model without it alone).
  [[nodiscard]] bool leaveOneOut() const;
  /// Replaces the folds (one entry per subject, fold numbers 0 … K−1, each used): e.g. the pairs of a round-robin
  /// round (direction_map_study.hpp). The models already built are dropped; images and landmarks stay read. Error
  /// (the folds unchanged) for the wrong length, a gap in the numbers, or an external model (one fold only).
  [[nodiscard]] Status setFolds(std::vector<std::size_t> foldOf);
  [[nodiscard]] const datasets::YaleDataset& dataset() const { return ds_; }
  /// The face model subject s is read with (its fold's, built without it), at `scale` model pixels per crop pixel.
  /// (With leave-lights-out, the model of all the lights' first half; run() reads each image with the other half's.)
  [[nodiscard]] const light::FaceModel& modelForSubject(std::size_t s, double scale) const {
    return modelFor(foldOf_[s], scale, 0);
  }
  /// Whether one model built elsewhere reads every subject (prepareWithModel).
  [[nodiscard]] bool external() const { return external_ != nullptr; }
  /// Which half of the flash directions an image's light is in (0 without a light split).
  [[nodiscard]] int lightHalf(const datasets::YaleImage& yi) const;
  /// Subject s's images in the fixed order the user's frames are taken from (--user-shape, --user-face, --daemon).
  [[nodiscard]] std::vector<std::size_t> userOrder(std::size_t s) const;
  /// An image of the dataset, read once (null with the reason in `error`).
  [[nodiscard]] const datasets::GrayImage* image(const std::filesystem::path& file, std::string* error) const;

 private:
  /// The model of a fold (without its subjects) from the photometric stereo of light half `half`, built once.
  const light::FaceModel& modelFor(std::size_t fold, double scale, int half) const;
  /// Builds that model (reads only what prepare() set: safe on several threads at once).
  [[nodiscard]] std::unique_ptr<light::FaceModel> buildModel(std::size_t fold, double scale, int half) const;
  using ModelKey = std::tuple<std::size_t, double, int>;  ///< (fold, scale, light half)
  /// Builds the models of `keys` not built yet, threads_ at once (run(): before the subjects start).
  void buildModels(const std::vector<ModelKey>& keys) const;
  /// The caches below are filled on first use from run()'s threads; each has its lock (nested only as landmarks or
  /// detected → images, never the other way). Behind a pointer so that the evaluation stays movable.
  struct CacheLocks {
    Mutex images, landmarks, detected, models;
  };
  std::unique_ptr<CacheLocks> locks_ = std::make_unique<CacheLocks>();
  int threads_ = 1;
  datasets::YaleDataset ds_;
  datasets::FaceModelBuildSettings build_;
  std::vector<std::vector<light::SubjectSurface>> surfaces_;  ///< [light half][subject]; one half: all the lights
  LightSplit split_ = LightSplit::None;
  std::unique_ptr<light::FaceModel> external_;          ///< prepareWithModel: the one model (surfaces_ is then empty)
  std::map<std::pair<double, double>, int> lightHalf_;  ///< (azimuth, elevation) → half, with a light split only
  std::shared_ptr<const face::DlibLandmarkModel> landmarkModel_;
  std::vector<std::vector<Vec2>> landmarks_;                ///< per subject (empty where the predictor failed)
  std::unique_ptr<face::DlibFaceDetector> cropLandmarker_;  ///< fits the 68 points in a bare crop
  mutable std::map<std::string, std::vector<Vec2>> cropLandmarks_
      FL_GUARDED_BY(locks_->landmarks);  ///< per image file (empty: the fit failed)
  [[nodiscard]] const std::vector<Vec2>& cropLandmarks(const datasets::YaleImage& yi) const;
  /// The median landmarks of `frames` frames of subject s other than image `skip` (empty if too few fitted).
  [[nodiscard]] std::vector<Vec2> userLandmarks(std::size_t s, std::size_t skip, int frames) const;
  /// The 68-point sets of `perSubject` (indexed by subject) of the subjects outside subject s's fold.
  [[nodiscard]] std::vector<std::vector<Vec2>> trainingLandmarks(
      std::size_t s, const std::vector<std::vector<Vec2>>& perSubject) const;
  /// The landmark template subject s is posed against, in the crop frame with `model`'s depth: the mean of
  /// `perSubject`'s sets outside its fold, or an external model's own (empty when there are none).
  [[nodiscard]] face::LandmarkTemplate foldTemplate(std::size_t s, const std::vector<std::vector<Vec2>>& perSubject,
                                                    const light::FaceModel& model) const;
  /// The first `frames` of the half of subject s's fixed order that does not hold image `skip`.
  [[nodiscard]] std::vector<std::size_t> userFaceFrames(std::size_t s, std::size_t skip, int frames) const;
  /// The user's face learnt from `frames` frames of subject s other than image `skip` by `shading` (its user shape
  /// as set), each read with `obs` (the crop's alignment and the user's pose), left set in `shading`; or the reason it
  /// could not be.
  [[nodiscard]] Result<light::UserFace> learnUserFace(std::size_t s, std::size_t skip, const UserFaceSettings& u,
                                                      light::ShadingEstimator& shading,
                                                      const FaceObservation& obs) const;
  /// Per subject: the landmarks of its frontal-lit crop found through a detect path (crop pixels; empty if missed),
  /// keyed by the settings that produce them.
  mutable std::map<std::string, std::vector<std::vector<Vec2>>> detectedFrontal_ FL_GUARDED_BY(locks_->detected);
  [[nodiscard]] const std::vector<std::vector<Vec2>>& detectedFrontalLandmarks(const DetectSettings& detect) const;
  std::vector<std::size_t> foldOf_;  ///< subject → fold
  std::vector<std::string> foldText_;
  void describeFolds();  ///< foldText_ from foldOf_
  mutable std::map<ModelKey, std::unique_ptr<light::FaceModel>> models_ FL_GUARDED_BY(locks_->models);
  mutable std::map<std::string, datasets::GrayImage> imageCache_
      FL_GUARDED_BY(locks_->images);  ///< every image is read once
};

}  // namespace facelight::eval
