#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "facelight/face/detector.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/face/roll.hpp"

namespace facelight::face {
namespace {

Result<cv::CascadeClassifier> loadCascade(const std::filesystem::path& file, const char* what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    return makeError("face: " + std::string(what) + " cascade " + file.string() +
                     ": no such file (Debian ships it in package opencv-data)");
  cv::CascadeClassifier c;
  try {
    if (!c.load(file.string()) || c.empty())
      return makeError("face: " + std::string(what) + " cascade " + file.string() + ": not a readable cascade file");
  } catch (const cv::Exception& e) {
    return makeError("face: " + std::string(what) + " cascade " + file.string() + ": " + e.what());
  }
  return c;
}

Vec2 ringCentre(const LandmarkTemplate& model, std::size_t first, std::size_t last) {
  Vec2 sum = Vec2::Zero();
  for (std::size_t i = first; i <= last; ++i) sum += model.points[i].head<2>();
  return sum / static_cast<double>(last - first + 1);
}

Vec2 centre(const cv::Rect& r) { return {r.x + 0.5 * r.width, r.y + 0.5 * r.height}; }

}  // namespace

struct HaarFaceDetector::Impl {
  cv::CascadeClassifier face;
  cv::CascadeClassifier eye;
  cv::Mat scratch;
  Vec2 modelLeftEye;   // the image-left eye in the model crop (the subject's right eye, iBUG 36-41)
  Vec2 modelRightEye;  // iBUG 42-47
};

HaarFaceDetector::HaarFaceDetector(std::unique_ptr<Impl> impl, HaarOptions options)
    : impl_(std::move(impl)), options_(std::move(options)) {}
HaarFaceDetector::~HaarFaceDetector() = default;

Result<std::unique_ptr<HaarFaceDetector>> HaarFaceDetector::create(const HaarOptions& options) {
  if (Status s = options.preprocess.validate(); !s) return s.error();
  if (!(options.scaleFactor > 1.0 && options.scaleFactor < 2.0))
    return makeError("face: Haar scaleFactor " + std::to_string(options.scaleFactor) + " not in (1, 2)");
  if (options.minNeighbors < 0 || options.minFaceSize_px < 16)
    return makeError("face: Haar minNeighbors must be >= 0 and minFaceSize_px >= 16");
  const LandmarkTemplate& model = options.model.points.empty() ? genericLandmarkTemplate() : options.model;
  if (model.points.size() != 68)
    return makeError("face: Haar detector needs a 68-point template for the eye positions, got " +
                     std::to_string(model.points.size()) + " points");
  if (!(options.boxInModel.width > 0 && options.boxInModel.height > 0))
    return makeError("face: Haar boxInModel must have a positive size");
  auto impl = std::make_unique<Impl>();
  auto face = loadCascade(options.faceCascade, "face");
  if (!face) return face.error();
  auto eye = loadCascade(options.eyeCascade, "eye");
  if (!eye) return eye.error();
  impl->face = std::move(*face);
  impl->eye = std::move(*eye);
  impl->modelLeftEye = ringCentre(model, 36, 41);
  impl->modelRightEye = ringCentre(model, 42, 47);
  return std::unique_ptr<HaarFaceDetector>(new HaarFaceDetector(std::move(impl), options));
}

Result<std::vector<FaceObservation>> HaarFaceDetector::detect(const ImageView& frame) {
  auto prepared = prepareFrame(frame, options_.preprocess, impl_->scratch);
  if (!prepared) return prepared.error();
  const cv::Mat* pre = &prepared->pre;
  const double f = options_.preprocess.resize;
  const int minFace = std::max(24, static_cast<int>(options_.minFaceSize_px * f));  // 24 px: the cascade window

  std::vector<cv::Rect> faces;
  std::vector<int> rejectLevels;
  std::vector<double> weights;
  impl_->face.detectMultiScale(*pre, faces, rejectLevels, weights, options_.scaleFactor, options_.minNeighbors, 0,
                               cv::Size(minFace, minFace), cv::Size(), true);
  std::vector<std::size_t> order(faces.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return weights[a] > weights[b]; });

  std::vector<FaceObservation> out;
  out.reserve(faces.size());
  for (std::size_t k : order) {
    const cv::Rect& fr = faces[k];
    FaceObservation obs;
    obs.box = Rect{fr.x / f, fr.y / f, fr.width / f, fr.height / f};
    obs.confidence = weights[k];
    // The eyes lie in the face box's upper half; search only there (as the thesis's pipeline does).
    const cv::Rect upper(fr.x, fr.y, fr.width, fr.height / 2);
    std::vector<cv::Rect> eyes;
    impl_->eye.detectMultiScale((*pre)(upper), eyes, 1.1, 3, 0, cv::Size(fr.width / 10, fr.width / 10),
                                cv::Size(fr.width / 2, fr.width / 2));
    std::sort(eyes.begin(), eyes.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
    // P_R: the strongest (largest) eye; P_L: the largest other one clearly apart from it horizontally.
    std::optional<Vec2> pr, pl;
    if (!eyes.empty()) pr = centre(eyes[0]);
    for (std::size_t i = 1; pr && i < eyes.size() && !pl; ++i) {
      const Vec2 c = centre(eyes[i]);
      if (std::abs(c.x() - pr->x()) > 0.2 * fr.width) pl = c;
    }
    const Vec2 boxCentre = centre(fr);
    double roll = 0;
    bool eyesUsable = false;
    if (pr && pl) {
      const Vec2 offs(upper.x, upper.y);
      const Vec2 r = *pr + offs, l = *pl + offs;
      roll = thesisRoll(r, l, boxCentre);
      // Eq. 3.1's third case (both eyes on one side of the centre) is the detector's own "no roll"; then the eyes are
      // not trusted for the placement either.
      eyesUsable = (r.x() - boxCentre.x()) * (l.x() - boxCentre.x()) < 0;
      if (eyesUsable) {
        const Vec2 imgLeft = (r.x() < l.x() ? r : l) / f;
        const Vec2 imgRight = (r.x() < l.x() ? l : r) / f;
        obs.landmarks = {imgLeft, imgRight};
      }
    }
    obs.roll = roll;
    std::optional<Similarity2> sim;
    if (eyesUsable) {
      auto s = fitSimilarity({impl_->modelLeftEye, impl_->modelRightEye}, obs.landmarks, roll);
      if (s) sim = *s;
    }
    if (!sim) {
      const Rect& m = options_.boxInModel;
      auto s =
          fitSimilarity({Vec2(m.x, m.y), Vec2(m.x + m.width, m.y + m.height)},
                        {Vec2(obs.box.x, obs.box.y), Vec2(obs.box.x + obs.box.width, obs.box.y + obs.box.height)}, 0.0);
      if (!s) return s.error();
      sim = *s;
    }
    obs.scale = sim->scale;
    obs.offset = sim->offset;
    obs.poseFromLandmarks = false;
    obs.R_cam_head = Quat(Eigen::AngleAxisd(roll, Vec3::UnitZ()));
    out.push_back(std::move(obs));
  }
  return out;
}

}  // namespace facelight::face
