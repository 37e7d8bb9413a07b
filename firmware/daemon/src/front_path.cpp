#include "facelight/daemon/front_path.hpp"

#include <fstream>
#include <iterator>

#include "facelight/datasets/landmark_template.hpp"

namespace facelight::daemon {

Result<light::FaceModel> loadFaceModelFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return makeError("face model '" + path + "': cannot open");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto m = light::parseFaceModel(bytes);
  if (!m) return makeError("face model '" + path + "': " + m.error().message);
  return m;
}

Result<std::unique_ptr<FrontPath>> FrontPath::create(std::shared_ptr<const face::DlibLandmarkModel> landmarks,
                                                     light::FaceModel model, FrontPathSettings settings) {
  if (!landmarks) return makeError("front path: no landmark model");
  if (model.landmarks.size() != 68)
    return makeError(
        "front path: the face model has no 68-point landmark template (rebuild it with facelight-facemodel)");
  if (!(settings.inputGamma > 0 && settings.inputGamma <= 5))
    return makeError("front path: input gamma " + std::to_string(settings.inputGamma) + " is outside (0, 5]");
  if (Status s = settings.pose.validate(); !s) return makeError("front path: " + s.error().message);
  std::unique_ptr<FrontPath> p(new FrontPath);
  p->settings_ = std::move(settings);
  p->model_ = std::make_unique<light::FaceModel>(std::move(model));
  face::DlibOptions o;
  o.preprocess = p->settings_.preprocess;
  o.adjustThreshold = p->settings_.adjustThreshold;
  o.model = datasets::templateInCropFrame(p->model_->landmarks, *p->model_);
  o.pose = p->settings_.pose;
  auto det = face::DlibFaceDetector::create(std::move(landmarks), o);
  if (!det) return makeError("front path: " + det.error().message);
  p->detector_ = std::move(*det);
  auto tracker = face::FaceTracker::create(*p->detector_, p->settings_.tracker);
  if (!tracker) return makeError("front path: " + tracker.error().message);
  p->tracker_.emplace(std::move(*tracker));
  light::ShadingSettings s = p->settings_.shading;
  s.prepare.inputGamma = p->settings_.inputGamma;
  p->estimator_ = std::make_unique<light::ShadingEstimator>(*p->model_, s);
  p->user_.emplace(p->settings_.user);
  p->sunCalibration_ = geo::SunPitchCalibration(p->settings_.sunCalibration);
  return p;
}

void FrontPath::resetUser() {
  user_->reset(*estimator_);
  sunCalibration_.clear();
}

FrontResult FrontPath::process(const ImageView& image, Timestamp stamp, std::uint32_t sequence,
                               const std::optional<geo::DeviceOrientation>& orientation,
                               const std::optional<geo::SpaInput>& site) {
  FrontResult r;
  r.stamp = stamp;
  r.sequence = sequence;
  r.front.stamp = stamp;
  auto face = tracker_->update(image);
  r.detected = tracker_->lastWasDetection();
  if (!face) {
    r.front.failure = "face: " + face.error().message;
    return r;
  }
  if (!face->has_value()) {
    r.front.failure = "no face in the frame";
    return r;
  }
  r.faceFound = true;
  r.face = **face;
  r.front = estimator_->estimate(image, **face);
  r.front.stamp = stamp;
  // The learner reads the light in the model's frame, as the estimator gives it; the sun's correction comes after.
  user_->observe(image, **face, r.front, *estimator_);
  const LightEstimate raw = r.front;
  if (settings_.calibrateWithSun && r.front.valid) r.front = sunCalibration_.corrected(r.front, r.face->R_cam_head);
  r.sunPitch_deg = radToDeg(sunCalibration_.pitch());
  r.sunPairs = sunCalibration_.count();
  if (!orientation) {
    r.note = "no device orientation at the frame's stamp yet: light in the front-camera frame only";
    return r;
  }
  auto chain = geo::FrameChain::create(settings_.T_device_front, settings_.T_device_back, *orientation);
  if (!chain) {
    r.note = "frame chain: " + chain.error().message;
    return r;
  }
  if (r.front.valid) r.world = chain->projectToWorld(r.front);
  if (!site) {
    r.note = "no site or clock configured: the astronomical sun is not compared";
    return r;
  }
  auto sun = geo::fuseEstimateWithSite(r.front, *chain, *site, geo::SolarAlgorithm::Fast, settings_.fusion);
  if (!sun) {
    r.note = "sun: " + sun.error().message;
    return r;
  }
  r.sun = std::move(*sun);
  if (settings_.calibrateWithSun && raw.valid && !raw.lights.empty()) {
    // The pair is the uncorrected light: the calibration is of the estimator's frame, not of its own output.
    const Mat3 rch = r.face->R_cam_head.normalized().toRotationMatrix();
    const DirectionalLight& l = raw.lights.front();
    r.sunPair = geo::sunCalibrationOutcomeName(sunCalibration_.add(
        rch.transpose() * l.direction, l.confidence, raw.overcast, chain->R_world_front() * rch, r.sun->astronomical));
  }
  return r;
}

}  // namespace facelight::daemon
