#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "facelight/face/detector.hpp"
#include "facelight/face/image_convert.hpp"

namespace facelight::face {

// ---- the shared landmark model ------------------------------------------------------------------------------------

struct DlibLandmarkModel::Impl {
  dlib::shape_predictor predictor;
};

DlibLandmarkModel::DlibLandmarkModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DlibLandmarkModel::~DlibLandmarkModel() = default;

Result<std::shared_ptr<const DlibLandmarkModel>> DlibLandmarkModel::load(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    return makeError("face: landmark model " + file.string() +
                     ": no such file (Debian ships it in package libdlib-data)");
  auto impl = std::make_unique<Impl>();
  try {
    dlib::deserialize(file.string()) >> impl->predictor;
  } catch (const std::exception& e) {
    return makeError("face: landmark model " + file.string() + ": not a dlib shape predictor: " + e.what());
  }
  if (impl->predictor.num_parts() != 68)
    return makeError("face: landmark model " + file.string() + " has " + std::to_string(impl->predictor.num_parts()) +
                     " parts, expected the 68 iBUG points");
  return std::shared_ptr<const DlibLandmarkModel>(new DlibLandmarkModel(std::move(impl)));
}

// ---- landmarks → similarity, box, pose ----------------------------------------------------------------------------

std::vector<double> SimilarityFit::weights68() const {
  std::vector<double> w(68);
  for (std::size_t i = 0; i < 68; ++i) w[i] = i <= 16 ? jaw : i <= 26 ? brows : i <= 35 ? nose : i <= 47 ? eyes : mouth;
  return w;
}

Status SimilarityFit::validate() const {
  for (double w : {jaw, brows, nose, eyes, mouth})
    if (!(w >= 0) || !std::isfinite(w)) return makeError("face: similarity group weights must be finite and >= 0");
  if (!(huber_px >= 0) || !std::isfinite(huber_px))
    return makeError("face: similarity Huber threshold must be finite and >= 0");
  return {};
}

Status HeadPoseOptions::validate() const {
  if (!(yawGain >= 0 && yawGain <= 1) || !(pitchGain >= 0 && pitchGain <= 1))
    return makeError("face: head pose gains must be in [0, 1]");
  return {};
}

Result<Similarity2> fitLandmarkSimilarity(const std::vector<Vec2>& landmarks68, const LandmarkTemplate& model,
                                          const SimilarityFit& fit) {
  if (landmarks68.size() != 68 || model.points.size() != 68)
    return makeError("face: landmark similarity needs 68 landmarks and a 68-point template, got " +
                     std::to_string(landmarks68.size()) + " and " + std::to_string(model.points.size()));
  if (Status s = fit.validate(); !s) return s.error();
  const std::vector<Vec2> src = templateXY(model);
  const std::vector<double> w = fit.weights68();
  if (fit.huber_px > 0) return fitRobustSimilarity(src, landmarks68, w, fit.huber_px);
  return fitWeightedSimilarity(src, landmarks68, w);
}

Result<Rect> boxFromLandmarks(const std::vector<Vec2>& landmarks68, const LandmarkTemplate& model,
                              const SimilarityFit& fit) {
  auto sim = fitLandmarkSimilarity(landmarks68, model, fit);
  if (!sim) return sim.error();
  const Rect& m = kDlibBoxInModel;
  const Vec2 c = sim->apply(Vec2(m.x + 0.5 * m.width, m.y + 0.5 * m.height));
  const double w = sim->scale * m.width, h = sim->scale * m.height;
  return Rect{c.x() - 0.5 * w, c.y() - 0.5 * h, w, h};
}

Result<std::vector<Vec2>> medianLandmarks(const std::vector<std::vector<Vec2>>& fits) {
  if (fits.empty()) return makeError("face: median of landmark fits needs at least one fit");
  const std::size_t n = fits.front().size();
  for (const auto& f : fits)
    if (f.size() != n) return makeError("face: median of landmark fits: the fits have different lengths");
  std::vector<Vec2> out(n);
  std::vector<double> xs(fits.size()), ys(fits.size());
  const std::size_t m = fits.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < m; ++k) xs[k] = fits[k][i].x(), ys[k] = fits[k][i].y();
    std::sort(xs.begin(), xs.end());
    std::sort(ys.begin(), ys.end());
    out[i] = m % 2 == 1 ? Vec2(xs[m / 2], ys[m / 2])
                        : Vec2(0.5 * (xs[m / 2 - 1] + xs[m / 2]), 0.5 * (ys[m / 2 - 1] + ys[m / 2]));
  }
  return out;
}

Status completeFromLandmarks(FaceObservation& face, const LandmarkTemplate& model,
                             const std::optional<PinholeIntrinsics>& camera, const SimilarityFit& fit,
                             const HeadPoseOptions& poseOptions) {
  const LandmarkTemplate& t = model.points.empty() ? genericLandmarkTemplate() : model;
  auto sim = fitLandmarkSimilarity(face.landmarks, t, fit);
  if (!sim) return sim.error();
  face.scale = sim->scale;
  face.roll = sim->roll;
  face.offset = sim->offset;
  face.poseFromLandmarks = false;
  face.R_cam_head = Quat(Eigen::AngleAxisd(sim->roll, Vec3::UnitZ()));
  if (!model.points.empty() && (camera || poseOptions.weakPerspective)) {
    Quat measured;
    if (poseOptions.weakPerspective) {
      auto pose = solveWeakPerspectivePose(face.landmarks, model, fit.weights68());
      if (!pose) return pose.error();
      measured = pose->R_cam_head;
    } else {
      auto pose = solveHeadPose(face.landmarks, model, *camera);
      if (!pose) return pose.error();
      measured = pose->R_cam_head;
    }
    auto shrunk = shrinkHeadPose(measured, poseOptions.yawGain, poseOptions.pitchGain);
    if (!shrunk) return shrunk.error();
    face.R_cam_head = *shrunk;
    // The turned head's weak-perspective view (face.hpp), fitted with the same landmark weights as the similarity
    // (which stays in scale, roll, offset for roll-only use).
    auto view = fitWeakPerspective(model, face.landmarks, face.R_cam_head, fit.weights68());
    if (!view) return view.error();
    face.viewScale = view->scale;
    face.viewOffset = view->offset;
    face.poseFromLandmarks = true;
  }
  return {};
}

// ---- the detector -------------------------------------------------------------------------------------------------

struct DlibFaceDetector::Impl {
  std::shared_ptr<const DlibLandmarkModel> model;
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  cv::Mat scratch;
};

DlibFaceDetector::DlibFaceDetector(std::unique_ptr<Impl> impl, DlibOptions options)
    : impl_(std::move(impl)), options_(std::move(options)) {}
DlibFaceDetector::~DlibFaceDetector() = default;

Result<std::unique_ptr<DlibFaceDetector>> DlibFaceDetector::create(std::shared_ptr<const DlibLandmarkModel> model,
                                                                   DlibOptions options) {
  if (!model) return makeError("face: dlib detector needs a loaded landmark model (DlibLandmarkModel::load)");
  if (Status s = options.preprocess.validate(); !s) return s.error();
  if (!options.model.points.empty() && options.model.points.size() != 68)
    return makeError("face: dlib detector's 3-D template must have the 68 iBUG points, got " +
                     std::to_string(options.model.points.size()));
  if (options.camera)
    if (Status s = options.camera->validate(); !s) return s.error();
  if (!std::isfinite(options.adjustThreshold)) return makeError("face: dlib adjustThreshold is not finite");
  if (Status s = options.pose.validate(); !s) return s.error();
  if (Status s = options.similarity.validate(); !s) return s.error();
  if (options.jitterBoxes < 0 || options.jitterBoxes > 6 ||
      !(options.jitterFraction >= 0 && options.jitterFraction < 0.5))
    return makeError("face: dlib box jitter needs 0-6 boxes and a fraction in [0, 0.5)");
  auto impl = std::make_unique<Impl>();
  impl->model = std::move(model);
  return std::unique_ptr<DlibFaceDetector>(new DlibFaceDetector(std::move(impl), std::move(options)));
}

std::string DlibFaceDetector::name() const {
  std::string n = "dlib/" + options_.preprocess.name();
  if (options_.refineLandmarks) n += "+refine";
  if (options_.jitterBoxes > 0) n += "+jitter" + std::to_string(options_.jitterBoxes);
  if (options_.adjustThreshold != 0) n += "+thr" + std::to_string(options_.adjustThreshold).substr(0, 5);
  return n;
}

namespace {

/// Runs the shape predictor on `img` (coordinates `f` times the frame's) for a box in frame pixels.
std::vector<Vec2> predict(const dlib::shape_predictor& sp, const cv::Mat& img, double f, const Rect& box) {
  const dlib::cv_image<unsigned char> dimg(img);
  const dlib::rectangle r(std::lround(box.x * f), std::lround(box.y * f), std::lround((box.x + box.width) * f) - 1,
                          std::lround((box.y + box.height) * f) - 1);
  const dlib::full_object_detection shape = sp(dimg, r);
  std::vector<Vec2> pts;
  pts.reserve(shape.num_parts());
  for (unsigned long i = 0; i < shape.num_parts(); ++i)
    pts.emplace_back(static_cast<double>(shape.part(i).x()) / f, static_cast<double>(shape.part(i).y()) / f);
  return pts;
}

/// The landmarks from `box`: with jitter, the coordinate-wise median over the box and its jittered copies; with
/// refinement, once more from the box the first landmarks imply.
std::vector<Vec2> shapeFromBox(const dlib::shape_predictor& sp, const cv::Mat& img, double f, const Rect& box,
                               const DlibOptions& o, const LandmarkTemplate& t) {
  auto fit = [&](const Rect& b) {
    if (o.jitterBoxes <= 0) return predict(sp, img, f, b);
    const double j = o.jitterFraction;
    // (dx, dy, ds) in box sizes: left, right, up, down, smaller, larger.
    constexpr double kPattern[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    std::vector<std::vector<Vec2>> fits{predict(sp, img, f, b)};
    for (int k = 0; k < std::min(o.jitterBoxes, 6); ++k) {
      const double* p = kPattern[k];
      const double s = 1 + j * p[2];
      const double cx = b.x + 0.5 * b.width + j * p[0] * b.width, cy = b.y + 0.5 * b.height + j * p[1] * b.height;
      fits.push_back(
          predict(sp, img, f, Rect{cx - 0.5 * s * b.width, cy - 0.5 * s * b.height, s * b.width, s * b.height}));
    }
    auto med = medianLandmarks(fits);
    return med ? *med : fits.front();
  };
  std::vector<Vec2> pts = fit(box);
  if (o.refineLandmarks) {
    auto b = boxFromLandmarks(pts, t, o.similarity);
    if (b) pts = fit(*b);
  }
  return pts;
}

}  // namespace

Result<FaceObservation> DlibFaceDetector::fitLandmarks(const ImageView& frame, const Rect& box) {
  auto gray = grayView(frame, impl_->scratch);
  if (!gray) return gray.error();
  if (!(box.width > 0 && box.height > 0) || !std::isfinite(box.x) || !std::isfinite(box.y))
    return makeError("face: landmark box is empty or not finite");
  cv::Mat img = *gray;
  double f = 1;
  if (options_.landmarksOnPreprocessed && !options_.preprocess.isIdentity()) {
    PreprocessOptions p = options_.preprocess;
    p.resize = 1.0;  // the shape predictor is scale-normalised: fit at the frame's resolution
    auto pre = preprocess(*gray, p);
    if (!pre) return pre.error();
    img = *pre;
  }
  FaceObservation obs;
  obs.box = box;
  const LandmarkTemplate& t = options_.model.points.empty() ? genericLandmarkTemplate() : options_.model;
  obs.landmarks = shapeFromBox(impl_->model->impl().predictor, img, f, box, options_, t);
  const std::optional<PinholeIntrinsics> cam =
      options_.camera.value_or(PinholeIntrinsics::assumed(frame.width, frame.height));
  if (Status s = completeFromLandmarks(obs, options_.model, cam, options_.similarity, options_.pose); !s)
    return s.error();
  return obs;
}

Result<std::vector<FaceObservation>> DlibFaceDetector::detect(const ImageView& frame) {
  auto prepared = prepareFrame(frame, options_.preprocess, impl_->scratch);
  if (!prepared) return prepared.error();
  const cv::Mat* pre = &prepared->pre;
  const cv::Mat* gray = &prepared->gray;
  const double f = options_.preprocess.resize;
  std::vector<dlib::rect_detection> dets;
  {
    const dlib::cv_image<unsigned char> dimg(*pre);
    impl_->detector(dimg, dets, options_.adjustThreshold);
  }
  std::sort(dets.begin(), dets.end(), [](const dlib::rect_detection& a, const dlib::rect_detection& b) {
    return a.detection_confidence > b.detection_confidence;
  });

  // Landmarks on the pre-processed image at frame resolution (or on the plain frame).
  cv::Mat lmImage = *gray;
  double lmScale = 1;
  if (options_.landmarksOnPreprocessed) {
    lmImage = *pre;
    lmScale = f;
  }
  const LandmarkTemplate& t = options_.model.points.empty() ? genericLandmarkTemplate() : options_.model;
  const std::optional<PinholeIntrinsics> cam =
      options_.camera.value_or(PinholeIntrinsics::assumed(frame.width, frame.height));

  std::vector<FaceObservation> out;
  out.reserve(dets.size());
  for (const dlib::rect_detection& d : dets) {
    FaceObservation obs;
    obs.box = Rect{d.rect.left() / f, d.rect.top() / f, (d.rect.right() - d.rect.left() + 1) / f,
                   (d.rect.bottom() - d.rect.top() + 1) / f};
    obs.confidence = d.detection_confidence;
    obs.landmarks = shapeFromBox(impl_->model->impl().predictor, lmImage, lmScale, obs.box, options_, t);
    if (Status s = completeFromLandmarks(obs, options_.model, cam, options_.similarity, options_.pose); !s)
      return s.error();
    out.push_back(std::move(obs));
  }
  return out;
}

}  // namespace facelight::face
