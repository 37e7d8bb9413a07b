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

Result<Similarity2> fitLandmarkSimilarity(const std::vector<Vec2>& landmarks68, const LandmarkTemplate& model) {
  if (landmarks68.size() != 68 || model.points.size() != 68)
    return makeError("face: landmark similarity needs 68 landmarks and a 68-point template, got " +
                     std::to_string(landmarks68.size()) + " and " + std::to_string(model.points.size()));
  std::vector<Vec2> src, dst;
  src.reserve(51);
  dst.reserve(51);
  for (std::size_t i = 17; i < 68; ++i) {
    src.emplace_back(model.points[i].head<2>());
    dst.push_back(landmarks68[i]);
  }
  return fitSimilarity(src, dst);
}

Result<Rect> boxFromLandmarks(const std::vector<Vec2>& landmarks68, const LandmarkTemplate& model) {
  auto sim = fitLandmarkSimilarity(landmarks68, model);
  if (!sim) return sim.error();
  const Rect& m = kDlibBoxInModel;
  const Vec2 c = sim->apply(Vec2(m.x + 0.5 * m.width, m.y + 0.5 * m.height));
  const double w = sim->scale * m.width, h = sim->scale * m.height;
  return Rect{c.x() - 0.5 * w, c.y() - 0.5 * h, w, h};
}

Status completeFromLandmarks(FaceObservation& face, const LandmarkTemplate& model,
                             const std::optional<PinholeIntrinsics>& camera) {
  const LandmarkTemplate& t = model.points.empty() ? genericLandmarkTemplate() : model;
  auto sim = fitLandmarkSimilarity(face.landmarks, t);
  if (!sim) return sim.error();
  face.scale = sim->scale;
  face.roll = sim->roll;
  face.offset = sim->offset;
  face.poseFromLandmarks = false;
  face.R_cam_head = Quat(Eigen::AngleAxisd(sim->roll, Vec3::UnitZ()));
  if (!model.points.empty() && camera) {
    auto pose = solveHeadPose(face.landmarks, model, *camera);
    if (!pose) return pose.error();
    face.R_cam_head = pose->R_cam_head;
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
  auto impl = std::make_unique<Impl>();
  impl->model = std::move(model);
  return std::unique_ptr<DlibFaceDetector>(new DlibFaceDetector(std::move(impl), std::move(options)));
}

std::string DlibFaceDetector::name() const {
  std::string n = "dlib/" + options_.preprocess.name();
  if (options_.refineLandmarks) n += "+refine";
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
  obs.landmarks = predict(impl_->model->impl().predictor, img, f, box);
  if (options_.refineLandmarks) {
    auto b =
        boxFromLandmarks(obs.landmarks, options_.model.points.empty() ? genericLandmarkTemplate() : options_.model);
    if (b) obs.landmarks = predict(impl_->model->impl().predictor, img, f, *b);
  }
  const std::optional<PinholeIntrinsics> cam =
      options_.camera.value_or(PinholeIntrinsics::assumed(frame.width, frame.height));
  if (Status s = completeFromLandmarks(obs, options_.model, cam); !s) return s.error();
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
    obs.landmarks = predict(impl_->model->impl().predictor, lmImage, lmScale, obs.box);
    if (options_.refineLandmarks) {
      auto b = boxFromLandmarks(obs.landmarks, t);
      if (b) obs.landmarks = predict(impl_->model->impl().predictor, lmImage, lmScale, *b);
    }
    if (Status s = completeFromLandmarks(obs, options_.model, cam); !s) return s.error();
    out.push_back(std::move(obs));
  }
  return out;
}

}  // namespace facelight::face
