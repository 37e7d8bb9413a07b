#include "facelight/daemon/front_path.hpp"

#include <cmath>
#include <cstdlib>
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

Result<CameraPhotometry> cameraPhotometryFromKeys(const std::string& response, double fNumber,
                                                  double calibration_cds_m2, const std::string& source,
                                                  const std::string& camera) {
  CameraPhotometry p;
  p.source = source;
  if (!(std::isfinite(fNumber) && fNumber > 0)) return makeError("f_number " + std::to_string(fNumber) + " is not > 0");
  p.fNumber = fNumber;
  p.calibration.saturation_cds_m2 = calibration_cds_m2;
  if (Status s = p.calibration.validate(); !s) return makeError("calibration_cds_m2: " + s.error().message);
  photometry::PixelEncoding enc;
  enc.bits = 8;
  if (response == "unknown" || response.empty()) {
    p.unknownWhy =
        source + ": the " + camera + " camera's response is unknown (board key cameras." + camera + ".response)";
    return p;
  }
  if (response == "srgb") {
    enc.response = photometry::CameraResponse::srgb();
  } else if (response == "linear") {
    enc.response = photometry::CameraResponse::linear();
  } else if (response.rfind("gamma ", 0) == 0) {
    char* end = nullptr;
    const double g = std::strtod(response.c_str() + 6, &end);
    auto r = photometry::CameraResponse::gamma(end && *end == '\0' ? g : -1);
    if (!r) return makeError("response '" + response + "': " + r.error().message);
    enc.response = *r;
  } else {
    return makeError("response '" + response + "' is not one of srgb, linear, \"gamma <g>\", unknown");
  }
  p.encoding = enc;
  return p;
}

FrontAbsoluteLight absoluteFrontLight(const LightEstimate& e, const FrameExposure& x, const CameraPhotometry& p) {
  FrontAbsoluteLight out;
  if (!p.encoding) {
    out.unknownWhy = p.unknownWhy.empty() ? "the front camera's response is unknown" : p.unknownWhy;
    return out;
  }
  if (!e.valid) {
    out.unknownWhy = "no estimate";
    return out;
  }
  auto exposure = photometry::exposureFromControls(x.exposure_us, x.analogueGain, 1.0, p.fNumber);
  if (!exposure) {
    out.unknownWhy = "exposure: " + exposure.error().message;
    return out;
  }
  // The fit's levels are 255 · the linearised code (ShadingSettings::prepare); its first light is the direct one.
  constexpr int kNominalSamples = 2000;  // the fit's face samples (order of magnitude: its σ is ~1/20 the albedo's)
  photometry::FaceShadingFit fit;
  fit.directIntensity = e.lights.empty() ? 0.0 : std::max(0.0, e.lights.front().intensity);
  fit.ambient = e.ambient.channel[1];
  fit.levelsFullScale = 255;
  if (auto s = photometry::intensitySigmaFromResidual(e.residualRms, kNominalSamples)) fit.directIntensitySigma = *s;
  if (auto s = photometry::intensitySigmaFromResidual(e.residualRms, kNominalSamples, 0.2821)) fit.ambientSigma = *s;
  fit.lightColour = e.lightColour;
  fit.ambientColour = e.ambientColour;
  fit.colourKnown = p.colour && e.colourKnown;
  // The frame's white balance, to be undone: only its colour temperature is recorded (V4L2, libcamera's
  // ColourTemperature), so its gains are whiteBalanceGainsForCct's. Without it the colour is not known.
  photometry::WhiteBalanceGains wb;
  std::string colourWhy;
  if (fit.colourKnown) {
    if (!x.whiteBalance_K) {
      fit.colourKnown = false;
      colourWhy = "the frame records no white balance";
    } else if (auto g = photometry::whiteBalanceGainsForCct(*x.whiteBalance_K)) {
      wb = *g;
    } else {
      fit.colourKnown = false;
      colourWhy = "white balance " + std::to_string(*x.whiteBalance_K) + " K: " + g.error().message;
    }
  } else if (p.colour) {
    colourWhy = "the frame's estimate has no colour";
  }
  auto a = photometry::absoluteFaceLight(fit, *exposure, p.calibration, p.albedo, wb, p.skin);
  if (!a) {
    out.unknownWhy = "absolute light: " + a.error().message;
    return out;
  }
  out.light = std::move(*a);
  if (!colourWhy.empty()) out.light->colourNote = colourWhy;
  if (e.saturatedShare > kClippedShare) {
    out.clipped = true;
    out.light->note = "the face is clipped (" + std::to_string(static_cast<int>(std::lround(100 * e.saturatedShare))) +
                      " % of its samples saturated): a lower bound; " + out.light->note;
  }
  return out;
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
  p->estimator_ = std::make_unique<light::ShadingEstimator>(*p->model_, s, p->settings_.clock);
  p->user_.emplace(p->settings_.user);
  p->sunCalibration_ = geo::SunPitchCalibration(p->settings_.sunCalibration);
  return p;
}

void FrontPath::resetUser() {
  user_->reset(*estimator_);
  sunCalibration_.clear();
}

const char* unitStateName(FrontResult::UnitState s) {
  switch (s) {
    case FrontResult::UnitState::None: return "none";
    case FrontResult::UnitState::Sun: return "sun";
    case FrontResult::UnitState::OtherLight: return "other-light";
    case FrontResult::UnitState::Overcast: return "overcast";
    case FrontResult::UnitState::Night: return "night";
  }
  return "?";
}

const char* unitSourceName(FrontResult::UnitSource s) {
  switch (s) {
    case FrontResult::UnitSource::None: return "";
    case FrontResult::UnitSource::Face: return "face";
    case FrontResult::UnitSource::FaceEphemerisElevation: return "face+ephemeris-elevation";
    case FrontResult::UnitSource::EphemerisHeading: return "ephemeris+heading";
  }
  return "?";
}

// The light the unit draws under, from what the frame read:
//   no site or clock      the face's strongest light as it reads it (source "face"), or overcast
//   night / overcast      no direct light
//   other light           a confident face light that is not the sun: the face's (a lamp, a reflection)
//   the sun agrees        the compass checked (HeadingOffsetEstimator over the agreeing frames' heading offsets, σ
//                         small enough): the ephemeris's sun, turned into the camera through the AHRS's orientation
//                         with its heading corrected ("ephemeris+heading": each frame's face error averages out and the
//                         compass's slow bias is what is estimated); before that, the face's azimuth with the
//                         ephemeris's elevation ("face+ephemeris-elevation": gravity fixes the elevation).
// The sun does not move in the world, so many frames in many head-to-sun geometries estimate the one bias better than
// any frame's 5–8°.
void FrontPath::updateUnitLight(FrontResult& r, const geo::FrameChain* chain) {
  chooseUnitLight(r, chain);
  if (r.unitLightFront) {
    r.unitLightDevice = (settings_.T_device_front.linear() * *r.unitLightFront).normalized();
    if (chain) r.unitLightEnu = (chain->R_world_front() * *r.unitLightFront).normalized();
  }
}

void FrontPath::chooseUnitLight(FrontResult& r, const geo::FrameChain* chain) {
  using S = FrontResult::UnitState;
  const bool faceLight = r.front.valid && !r.front.lights.empty();
  if (!r.sun) {
    if (faceLight && !r.front.overcast) {
      r.unitState = S::Sun;
      r.unitLightFront = r.front.lights.front().direction.normalized();
      r.unitSource = FrontResult::UnitSource::Face;
    } else if (faceLight) {
      r.unitState = S::Overcast;
    }
    return;
  }
  const geo::SunFusionResult& f = *r.sun;
  if (settings_.useHeadingCheck && f.verdict == geo::SunVerdict::Agrees && f.headingObservable) {
    heading_.update(f.headingOffset, f.headingOffsetSigma);
    ++headingUpdates_;
  }
  if (heading_.hasEstimate()) {
    r.headingOffset_deg = radToDeg(heading_.offset());
    r.headingOffsetSigma_deg = radToDeg(heading_.sigma());
  }
  r.headingUpdates = headingUpdates_;
  const bool checked = settings_.useHeadingCheck && headingUpdates_ >= settings_.headingMinUpdates &&
                       heading_.sigma() < degToRad(settings_.headingMaxSigma_deg);
  const Mat3 R_front_world = chain->R_world_front().transpose();
  if (checked && f.astronomical.z() > 0) {
    // The AHRS's world is turned by the offset from the true one: undo it on the ephemeris's sun (headingCorrection
    // maps the AHRS world onto the true one, so its inverse maps the true sun into the AHRS world).
    const Vec3 sunAhrs = geo::headingCorrection(heading_.offset()).conjugate() * f.astronomical;
    r.ephemerisSunFront = (R_front_world * sunAhrs).normalized();
  }
  switch (f.verdict) {
    case geo::SunVerdict::Night: r.unitState = S::Night; return;
    case geo::SunVerdict::Overcast: r.unitState = S::Overcast; return;
    case geo::SunVerdict::OtherLight:
      r.unitState = S::OtherLight;
      r.unitLightFront = r.front.lights.front().direction.normalized();
      r.unitSource = FrontResult::UnitSource::Face;
      return;
    case geo::SunVerdict::Agrees: break;
  }
  r.unitState = S::Sun;
  if (r.ephemerisSunFront) {
    r.unitLightFront = r.ephemerisSunFront;
    r.unitSource = FrontResult::UnitSource::EphemerisHeading;
    return;
  }
  const Vec3 faceWorld = chain->R_world_front() * r.front.lights.front().direction.normalized();
  const double horizontal = std::hypot(faceWorld.x(), faceWorld.y());
  const double el = elevationFromEnu(f.astronomical);
  Vec3 world = faceWorld;
  if (horizontal > 1e-6)
    world = Vec3(faceWorld.x() / horizontal * std::cos(el), faceWorld.y() / horizontal * std::cos(el), std::sin(el));
  r.unitLightFront = (R_front_world * world).normalized();
  r.unitSource = FrontResult::UnitSource::FaceEphemerisElevation;
}

FrontResult FrontPath::process(const ImageView& image, Timestamp stamp, std::uint32_t sequence,
                               const std::optional<geo::DeviceOrientation>& orientation,
                               const std::optional<geo::SpaInput>& site, const FrameExposure& exposure) {
  // The stages' times: face and the estimator's are measured inside; "world" is the rest of the frame (the user, the
  // frames, the sun, the compass check).
  auto now = [this] { return settings_.clock ? settings_.clock() : 0.0; };
  const double t0 = now();
  FrontResult r = readFrame(image, stamp, sequence, orientation, site);
  if (r.faceFound) r.absolute = absoluteFrontLight(r.front, exposure, settings_.photometry);
  double inside = 0;
  for (const StageTiming& t : r.front.timings) inside += t.ms;
  r.front.timings.push_back({"world", std::max(0.0, now() - t0 - inside)});
  return r;
}

FrontResult FrontPath::readFrame(const ImageView& image, Timestamp stamp, std::uint32_t sequence,
                                 const std::optional<geo::DeviceOrientation>& orientation,
                                 const std::optional<geo::SpaInput>& site) {
  auto now = [this] { return settings_.clock ? settings_.clock() : 0.0; };
  const double t0 = now();
  FrontResult r;
  r.stamp = stamp;
  r.sequence = sequence;
  r.front.stamp = stamp;
  // The scene policy's detection cadence: from the unit's turn rate since the last frame with an orientation.
  if (orientation) {
    if (lastOrientation_ && stamp > lastOrientation_->first) {
      const double dt = std::chrono::duration<double>(stamp - lastOrientation_->first).count();
      const double angle = lastOrientation_->second.angularDistance(orientation->R_world_device);
      r.turnRate_dps = radToDeg(angle) / dt;
    }
    lastOrientation_.emplace(stamp, orientation->R_world_device);
  }
  r.plan = scene::planFront({r.turnRate_dps, lastHadFace_}, settings_.scenePolicy);
  tracker_->setDetectEvery(r.plan.detectEvery);
  auto face = tracker_->update(image);
  const double faceMs = now() - t0;
  r.front.timings.push_back({"face", faceMs});
  r.detected = tracker_->lastWasDetection();
  lastHadFace_ = face && face->has_value();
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
  r.front.timings.insert(r.front.timings.begin(), {"face", faceMs});

  // The learner reads the light in the model's frame, as the estimator gives it; the sun's correction comes after.
  user_->observe(image, **face, r.front, *estimator_);
  const LightEstimate raw = r.front;
  if (settings_.calibrateWithSun && r.front.valid) r.front = sunCalibration_.corrected(r.front, r.face->R_cam_head);
  r.sunPitch_deg = radToDeg(sunCalibration_.pitch());
  r.sunPairs = sunCalibration_.count();
  if (!orientation) {
    r.note = "no device orientation at the frame's stamp yet: light in the front-camera frame only";
    updateUnitLight(r, nullptr);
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
    updateUnitLight(r, &*chain);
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
  updateUnitLight(r, &*chain);
  return r;
}

}  // namespace facelight::daemon
