#include "facelight/daemon/daemon.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facelight/daemon/json_text.hpp"
#include "facelight/daemon/snapshot.hpp"

namespace facelight::daemon {
namespace {

constexpr std::size_t kEvents = 32;

using nlohmann::json;

json vecJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

double ms(Duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

}  // namespace

nlohmann::json estimateJson(const FrontResult& r) {
  json j{{"kind", "front"},
         {"stamp_ns", r.stamp.sinceEpoch.count()},
         {"sequence", r.sequence},
         {"face", r.faceFound},
         {"detected", r.detected},
         {"valid", r.front.valid},
         {"overcast", r.front.overcast},
         {"residual_rms", r.front.residualRms},
         {"saturated_share", r.front.saturatedShare}};
  if (!r.front.failure.empty()) j["failure"] = r.front.failure;
  if (!r.note.empty()) j["note"] = r.note;
  j["detect_every"] = r.plan.detectEvery;  // the scene policy's (scene/scene_policy.hpp)
  if (!r.plan.leftOut.empty()) j["left_out"] = r.plan.leftOut;
  if (r.turnRate_dps) j["turn_rate_dps"] = *r.turnRate_dps;
  json lights = json::array();
  for (std::size_t i = 0; i < r.front.lights.size(); ++i) {
    const DirectionalLight& l = r.front.lights[i];
    json lj{{"camera", vecJson(l.direction)},
            {"intensity", l.intensity},
            {"confidence", l.confidence},
            {"spread_deg", radToDeg(l.spread)}};
    if (r.world && i < r.world->estimate.lights.size()) {
      const DirectionalLight& w = r.world->estimate.lights[i];
      lj["world_enu"] = vecJson(w.direction);
      lj["world_spread_deg"] = radToDeg(w.spread);
      const double el = std::asin(std::clamp(w.direction.z(), -1.0, 1.0));
      double az = std::atan2(w.direction.x(), w.direction.y());
      if (az < 0) az += 2 * kPi;
      lj["azimuth_deg"] = radToDeg(az);
      lj["elevation_deg"] = radToDeg(el);
    }
    lights.push_back(std::move(lj));
  }
  j["lights"] = std::move(lights);
  json t = json::object();
  for (const StageTiming& s : r.front.timings) t[s.stage] = s.ms;
  j["timings_ms"] = std::move(t);
  if (r.face) {
    j["head"] = {{"roll_deg", radToDeg(r.face->roll)}, {"pose_from_landmarks", r.face->poseFromLandmarks}};
    // Where the face was (a contact sheet redraws the frame as the estimator saw it): the box and the landmarks,
    // rounded to 0.1 px (x0, y0, x1, y1, ...).
    const Rect& b = r.face->box;
    j["face_box"] = {b.x, b.y, b.width, b.height};
    json pts = json::array();
    for (const Vec2& p : r.face->landmarks) {
      pts.push_back(std::round(p.x() * 10) / 10);
      pts.push_back(std::round(p.y() * 10) / 10);
    }
    j["landmarks"] = std::move(pts);
  }
  if (r.front.valid) {
    json sh = json::array();
    for (double c : r.front.ambient.channel[0]) sh.push_back(c);
    j["ambient_sh"] = std::move(sh);  // the first channel's incident radiance, bands 0..2 (conventions.hpp)
  }
  if (r.sun)
    j["sun"] = {{"verdict", geo::sunVerdictName(r.sun->verdict)},
                {"disagreement_deg", radToDeg(r.sun->disagreement)},
                {"health", r.sun->health},
                {"heading_offset_deg", radToDeg(r.sun->headingOffset)},
                {"heading_observable", r.sun->headingObservable},
                {"reason", r.sun->reason}};
  if (r.sunPairs > 0 || !r.sunPair.empty())
    j["sun_calibration"] = {{"pitch_deg", r.sunPitch_deg}, {"pairs", r.sunPairs}, {"this_frame", r.sunPair}};
  json unit{{"state", unitStateName(r.unitState)}};
  if (r.unitLightFront) unit["front"] = vecJson(*r.unitLightFront);
  if (r.unitLightDevice) unit["device"] = vecJson(*r.unitLightDevice);
  if (r.unitLightEnu) unit["enu"] = vecJson(*r.unitLightEnu);
  if (r.unitSource != FrontResult::UnitSource::None) unit["source"] = unitSourceName(r.unitSource);
  j["unit_sun"] = std::move(unit);
  if (r.headingOffset_deg)
    j["heading_check"] = {
        {"offset_deg", *r.headingOffset_deg}, {"sigma_deg", r.headingOffsetSigma_deg}, {"updates", r.headingUpdates}};
  if (r.faceFound) {
    // Absolute light (issue 28; photometry::absoluteFaceLight): the direct light's illuminance on a plane facing it,
    // the ambient's mean luminance (L_00·Y_00) and SH, 1-σ; null with the reason where the response is unknown.
    if (const auto& a = r.absolute.light) {
      j["sun_lux"] = a->directIlluminance_lux.value;
      j["sun_lux_sigma"] = a->directIlluminance_lux.sigma;
      if (r.absolute.clipped) j["sun_lux_clipped"] = true;  // a lower bound (FrontAbsoluteLight::clipped)
      j["ambient_cd_m2"] = a->ambientL00_cdm2.value * 0.28209479177387814;
      j["ambient_cd_m2_sigma"] = a->ambientL00_cdm2.sigma * 0.28209479177387814;
      j["ambient_sh_cd_m2"] = a->ambientLuminance_cdm2;
      // Colour (a colour front camera): the direct light's and the ambient's CCT with the 1-σ of the skin prior,
      // their linear RGB (luminance 1) and the difference in mired (nearly free of the skin); null with the reason.
      auto cct = [&](const char* key, const char* sigmaKey, const char* rgbKey, const photometry::Cct& c, double sigma,
                     const Vec3& rgb) {
        if (c.cct_K > 0) {
          j[key] = c.cct_K;
          j[sigmaKey] = sigma;
          j[rgbKey] = vecJson(rgb);
        } else {
          j[key] = nullptr;
        }
      };
      cct("cct_K", "cct_K_sigma", "sun_rgb", a->directCct, a->directCctSigma_K, a->directColourRgb);
      cct("ambient_cct_K", "ambient_cct_K_sigma", "ambient_rgb", a->ambientCct, a->ambientCctSigma_K,
          a->ambientColourRgb);
      if (a->directCct.cct_K > 0 && a->ambientCct.cct_K > 0) j["sun_minus_ambient_mired"] = a->directMinusAmbient_mired;
      if (!a->colourNote.empty()) j["cct_unknown"] = a->colourNote;
      j["absolute_note"] = a->note;
    } else {
      j["sun_lux"] = nullptr;
      j["sun_lux_sigma"] = nullptr;
      j["ambient_cd_m2"] = nullptr;
      j["cct_K"] = nullptr;
      j["absolute_light_unknown"] = r.absolute.unknownWhy;
    }
  }
  return j;
}

ImageView frameView(const drivers::Frame& frame, cv::Mat& decoded, bool colour, bool convertYuv) {
  if (drivers::isCompressed(frame.format().fourcc)) {
    const drivers::FramePlane& p = frame.planes().front();
    decoded = cv::imdecode(cv::Mat(1, static_cast<int>(p.bytesUsed), CV_8UC1, const_cast<std::uint8_t*>(p.data)),
                           colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
    if (decoded.empty()) return {};
    return ImageView{decoded.data, decoded.cols, decoded.rows, decoded.step[0],
                     colour ? PixelFormat::Bgr8 : PixelFormat::Gray8};
  }
  auto v = frame.image();
  if (!v) return {};
  if (!colour || !convertYuv || (v->format != PixelFormat::Yuyv && v->format != PixelFormat::Nv12)) return *v;
  auto* data = const_cast<std::uint8_t*>(v->data);
  if (v->format == PixelFormat::Yuyv) {
    cv::cvtColor(cv::Mat(v->height, v->width, CV_8UC2, data, v->stride), decoded, cv::COLOR_YUV2BGR_YUYV);
  } else {
    // NV12: the chroma plane follows the luma contiguously (Frame::image checks it for NV12M); all of it must be there.
    const auto& planes = frame.planes();
    std::size_t bytes = 0;
    for (const drivers::FramePlane& p : planes) bytes += p.bytesUsed;
    if (v->height % 2 || bytes < v->stride * static_cast<std::size_t>(v->height) * 3 / 2) return {};
    cv::cvtColor(cv::Mat(v->height * 3 / 2, v->width, CV_8UC1, data, v->stride), decoded, cv::COLOR_YUV2BGR_NV12);
  }
  return ImageView{decoded.data, decoded.cols, decoded.rows, decoded.step[0], PixelFormat::Bgr8};
}

namespace {

json backJson(const BackResult& r) {
  json j{{"stamp_ns", r.stamp.sinceEpoch.count()},
         {"sequence", r.sequence},
         {"marker", r.markerFound},
         {"sun_lit", r.sunLit},
         {"sun_elevation_from_ephemeris", r.ephemeris},
         {"sun_from_marker", r.sunFromMarker},
         {"presented", r.presented},
         {"ms", r.ms},
         {"cpu_ms", r.cpuMs}};
  if (r.marker) {
    const Vec3 t = r.marker->T_backcam_marker.translation();
    j["marker_distance_m"] = t.norm();
    j["marker_tags"] = r.marker->tagsUsed;
    j["marker_reprojection_px"] = r.marker->reprojRms_px;
  }
  if (r.sunLit) j["sun_marker"] = {r.sunMarker.x(), r.sunMarker.y(), r.sunMarker.z()};
  if (std::isfinite(r.shadedSunTest)) j["shaded_sun_test"] = r.shadedSunTest;
  if (r.markerFound) {
    // How the find was exposed (issue 28): the camera's own mapping or Reinhard (and why), the ground's light.
    const BackPhotometry& p = r.photometry;
    j["display"] = p.display;
    if (!p.displayWhy.empty()) j["display_unknown"] = p.displayWhy;
    if (p.signalPerLuminance > 0) j["signal_per_cd_m2"] = p.signalPerLuminance;
    j["ground_lux"] = p.groundLux ? json(*p.groundLux) : json(nullptr);
    if (p.groundLuxSigma) j["ground_lux_sigma"] = *p.groundLuxSigma;
    if (p.groundCct_K) j["ground_cct_K"] = *p.groundCct_K;
    if (!p.groundWhy.empty()) j["ground_lux_unknown"] = p.groundWhy;
    j["light_level_source"] = p.levelSource;
    j["light_level_scale"] = p.levelScale;
    j["drawn_sun_lux"] = p.sunLux;
    j["drawn_sky_lux"] = p.skyLux;
    j["shadow_ratio"] = p.shadowRatio;
  }
  if (!r.leftOut.empty()) j["left_out"] = r.leftOut;
  if (!r.note.empty()) j["note"] = r.note;
  return j;
}

json recordingJson(const RecordingSummary& r) {
  json j{{"recording", r.open},
         {"file", r.file},
         {"state", r.state},
         {"records", r.records},
         {"bytes", r.bytes},
         {"seconds", r.seconds},
         {"frames", r.frames},
         {"dropped", r.dropped},
         {"imu_samples", r.imuSamples},
         {"gpio_events", r.gpioEvents},
         {"source_events", r.sourceEvents}};
  if (!r.message.empty()) j["message"] = r.message;
  if (r.limitBytes > 0) j["limit_bytes"] = r.limitBytes;
  return j;
}

json statsJson(const drivers::FrameSourceStats& s) {
  return {{"frames", s.frames},     {"dropped", s.dropped},         {"stalls", s.stalls},
          {"restarts", s.restarts}, {"disconnects", s.disconnects}, {"reconnects", s.reconnects},
          {"corrupt", s.corrupt},   {"reordered", s.reordered},     {"pool_exhausted", s.poolExhausted}};
}

}  // namespace

json backLogJson(const BackResult& r, const Iso3& T_device_back, std::optional<double> lightAge_ms,
                 std::optional<double> latency_ms) {
  json j = backJson(r);
  j["kind"] = "back";
  if (r.marker) {
    const Iso3 T_marker_cam = r.marker->T_backcam_marker.inverse();
    j["marker_cam"] = vecJson(T_marker_cam.translation());
    const Quat q(T_marker_cam.linear());
    j["marker_q"] = {q.w(), q.x(), q.y(), q.z()};
    if (r.sunLit)
      j["sun_device"] =
          vecJson((T_device_back.linear() * r.marker->T_backcam_marker.linear() * r.sunMarker).normalized());
  }
  j["lights_drawn"] = r.sunLit ? 1 : 0;
  if (lightAge_ms) j["light_age_ms"] = *lightAge_ms;
  if (latency_ms) j["latency_ms"] = *latency_ms;
  return j;
}

Daemon::Daemon(DaemonSources sources, std::unique_ptr<FrontPath> front, DaemonSettings settings, Sink sink)
    : sources_(std::move(sources)),
      front_(std::move(front)),
      settings_(std::move(settings)),
      sink_(std::move(sink)),
      recorder_(settings_.recorder),
      history_(settings_.orientationCapacity),
      lights_(settings_.lightHold) {
  if (front_) user_.stage = front_->user().stage();
  captureId_ = beats_.add("capture");
  estimateId_ = beats_.add("estimate");
  if (sources_.imu) imuId_ = beats_.add("imu");
  if (sources_.back) {
    backCaptureId_ = beats_.add("back-capture");
    renderId_ = beats_.add("render");
  }
}

Daemon::~Daemon() {
  requestStop();
  join();
}

Status Daemon::start() {
  if (!threads_.empty()) return makeError("facelightd: already started");
  if (!sources_.front) return makeError("facelightd: no front camera source");
  if (!front_) return makeError("facelightd: no front path");
  if (settings_.pollTimeout <= std::chrono::milliseconds(0)) return makeError("facelightd: poll timeout must be > 0");
  if (Status s = motion::validate(settings_.ahrs); !s) return makeError("facelightd: AHRS: " + s.error().message);
  if (static_cast<bool>(sources_.back) != static_cast<bool>(sources_.makeBackStage))
    return makeError("facelightd: a back camera needs its back stage, and a back stage its camera");
  if (Status s = sources_.front->start(); !s)
    return makeError("facelightd: front camera " + sources_.front->name() + ": " + s.error().message);
  if (sources_.back) {
    if (Status s = sources_.back->start(); !s) {
      sources_.front->stop();
      return makeError("facelightd: back camera " + sources_.back->name() + ": " + s.error().message);
    }
  }
  startedAt_ = drivers::monotonicNow();
  threads_.emplace_back([this] { captureLoop(*sources_.front, frames_, captureId_, captureEnded_, "front"); });
  if (sources_.back) {
    threads_.emplace_back([this] { captureLoop(*sources_.back, backFrames_, backCaptureId_, backEnded_, "back"); });
    threads_.emplace_back([this] { renderLoop(); });
  }
  threads_.emplace_back([this] { estimateLoop(); });
  if (sources_.imu)
    threads_.emplace_back([this] { imuLoop(); });
  else
    imuEnded_ = true;
  return {};
}

void Daemon::requestStop() {
  stop_ = true;
  frames_.close();
  backFrames_.close();
  orientationCv_.notifyAll();
  { Lock lock(stateMutex_); }  // a waiter between its predicate and its wait sees stop_ now
  lightCv_.notifyAll();
  snapshotCv_.notifyAll();  // a snapshot request waiting for frames that will not come
}

void Daemon::join() {
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  (void)recorder_.stop();  // an open recording ends with the workers, everything they offered written
  finished_ = true;
}

std::optional<std::string> Daemon::fatal() const {
  Lock lock(stateMutex_);
  return fatal_;
}

void Daemon::noteEvent(std::string text) {
  Lock lock(stateMutex_);
  events_.push_back(std::move(text));
  while (events_.size() > kEvents) events_.pop_front();
}

void Daemon::finishIfDone() {
  // Nothing left once the frames ended and were all read — none waiting in a mailbox and none in a worker's hands
  // (read after the mailboxes: a take counts its frame in hand before the slot reads empty); the IMU alone keeps
  // nothing alive.
  if (!captureEnded_ || (sources_.back && !backEnded_)) return;
  if (frames_.pending() || (sources_.back && backFrames_.pending())) return;
  if (framesInHand_.load() == 0) finished_ = true;
}

void Daemon::captureLoop(drivers::FrameSource& src, drivers::LatestMailbox<drivers::Frame>& box, std::size_t beat,
                         std::atomic<bool>& ended, const char* which) {
  struct StopOnExit {  // every way out of the loop stops the stream (frames still held stay readable)
    drivers::FrameSource& s;
    ~StopOnExit() { s.stop(); }
  } stopOnExit{src};
  while (!stop_) {
    drivers::NextFrame n = src.next(settings_.pollTimeout);
    for (drivers::SourceEvent& e : src.takeEvents()) {
      noteEvent(std::string(drivers::toString(e.kind)) + " (" + src.name() + "): " + e.detail);
      recorder_.offer(drivers::recording::StreamEvent{which, e});
    }
    std::uint64_t got = 0;
    switch (n.status) {
      case drivers::NextStatus::Frame:
        recorder_.offer(n.frame);  // a copy, when recording: the buffer is not held for the disk
        if (settings_.losslessFrames)
          while (!stop_ && !box.waitUntilEmpty(settings_.pollTimeout)) beats_.beat(beat, drivers::monotonicNow());
        box.put(std::move(n.frame));
        got = 1;
        beats_.setState(beat, "streaming");
        break;
      case drivers::NextStatus::Timeout: beats_.setState(beat, "waiting"); break;
      case drivers::NextStatus::Disconnected:
        // The source reopens the device on later calls; the loop keeps turning (and beating) meanwhile.
        beats_.setState(beat, "disconnected");
        break;
      case drivers::NextStatus::EndOfStream:
        ended = true;
        beats_.finish(beat, drivers::monotonicNow());
        return;
      case drivers::NextStatus::Failed: {
        Lock lock(stateMutex_);
        fatal_ = std::string(which) + " camera " + src.name() + " failed: " + n.message;
        events_.push_back(*fatal_);
      }
        ended = true;
        beats_.fail(beat, "failed");  // unhealthy from now on: no more watchdog pings
        return;
    }
    beats_.beat(beat, drivers::monotonicNow(), got);
  }
}

void Daemon::imuLoop() {
  drivers::ImuSource& src = *sources_.imu;
  while (!stop_) {
    drivers::ImuRead r = src.next(settings_.pollTimeout);
    std::uint64_t got = 0;
    if (r.status == drivers::ImuReadStatus::EndOfStream) {
      imuEnded_ = true;
      orientationCv_.notifyAll();
      beats_.finish(imuId_, drivers::monotonicNow());
      return;
    }
    if (r.status == drivers::ImuReadStatus::Fault) {
      {
        Lock lock(orientationMutex_);
        ++imuFaults_;
        imuFaultLatest_ = true;
        lastImuFault_ = r.error.message;
      }
      noteEvent("IMU fault (" + src.describe() + "): " + r.error.message);
      beats_.setState(imuId_, "fault");
      // A chip that NACKs fails at once on every call: back off one poll period instead of spinning on the bus.
      std::this_thread::sleep_for(settings_.pollTimeout);
    } else if (r.status == drivers::ImuReadStatus::Sample) {
      got = 1;
      Lock lock(orientationMutex_);
      if (settings_.losslessFrames) {
        // A fast replay: hold this sample until the frames catch up (the estimator notifies; before its first frame
        // nothing is known, so wait for it), beating meanwhile.
        while (!stop_ && (!newestFrame_ || r.sample.stamp - *newestFrame_ > settings_.losslessImuLead)) {
          orientationCv_.waitFor(lock, settings_.pollTimeout);
          beats_.beat(imuId_, drivers::monotonicNow());
        }
      }
      recorder_.offer(r.sample);
      ++imuSamples_;
      imuFaultLatest_ = false;
      if (Status s = motion::update(ahrs_, settings_.ahrs, r.sample); !s) ++ahrsRefused_;
      if (ahrs_.aligned) (void)history_.push(r.sample.stamp, ahrs_.q_world_device, ahrs_.omega_radps);
      // Passed, whether or not it gave an orientation: a frame waiting for this stamp has all the IMU will say.
      if (!newestImu_ || r.sample.stamp > *newestImu_) newestImu_ = r.sample.stamp;
      beats_.setState(imuId_, ahrs_.diag.initialising ? "aligning" : "tracking");
    }
    if (got) orientationCv_.notifyAll();
    beats_.beat(imuId_, drivers::monotonicNow(), got);
  }
}

std::optional<geo::DeviceOrientation> Daemon::orientationAt(Timestamp t) {
  if (!sources_.imu) return std::nullopt;
  Lock lock(orientationMutex_);
  if (!newestFrame_ || t > *newestFrame_) newestFrame_ = t;
  orientationCv_.notifyAll();  // a lossless replay's IMU thread may be waiting for the frames
  // Pair by stamp, never by "latest": wait (bounded) until the IMU has passed the frame's stamp.
  const Duration wait = settings_.losslessFrames ? settings_.losslessWait : settings_.orientationWait;
  (void)orientationCv_.waitFor(lock, wait, [&]() FL_REQUIRES(orientationMutex_) {
    return stop_.load() || imuEnded_.load() || (newestImu_ && *newestImu_ >= t);
  });
  auto q = history_.at(t, settings_.maxExtrapolation);
  if (!q) return std::nullopt;
  return geo::DeviceOrientation{
      *q, geo::orientationCovariance(degToRad(settings_.tiltSigma_deg), degToRad(settings_.headingSigma_deg))};
}

std::optional<Quat> Daemon::orientationHeld(Timestamp t) const {
  if (!sources_.imu) return std::nullopt;
  Lock lock(orientationMutex_);
  auto q = history_.at(t, settings_.maxExtrapolation);
  if (!q) return std::nullopt;
  return *q;
}

std::optional<Daemon::TakenFrame> Daemon::takeFrame(drivers::LatestMailbox<drivers::Frame>& box, std::size_t beat,
                                                    const std::atomic<bool>& ended, cv::Mat& decoded, bool back,
                                                    bool colour) {
  std::optional<drivers::Frame> frame = box.take(settings_.pollTimeout, &framesInHand_);
  InHand hand(frame ? &framesInHand_ : nullptr);  // an unreadable frame is done with on return
  if (!frame || !frame->valid()) {
    hand.release();  // before finishIfDone: an invalid frame is done with
    beats_.setState(beat, ended ? "idle" : "waiting");
    beats_.beat(beat, drivers::monotonicNow());
    finishIfDone();
    return std::nullopt;
  }
  const ImageView view = frameView(*frame, decoded, back || colour, !back && colour);
  if (!view.data) {
    {
      Lock lock(stateMutex_);
      ++(back ? backUnreadable_ : unreadable_);
    }
    beats_.beat(beat, drivers::monotonicNow());
    return std::nullopt;
  }
  return TakenFrame{std::move(frame), view, std::move(hand)};
}

void Daemon::estimateLoop() {
  cv::Mat decoded;
  // Colour costs a decode (or a YUV conversion) per frame: only where it is reported — a colour camera whose
  // response is known (without it there is no absolute light to colour).
  const CameraPhotometry& photometry = front_->settings().photometry;
  const bool frontColour = photometry.colour && photometry.encoding.has_value();
  while (!stop_) {
    // A colour front camera's face is read in colour (its light's colour: photometry::absoluteFaceLight).
    std::optional<TakenFrame> taken = takeFrame(frames_, estimateId_, captureEnded_, decoded, false, frontColour);
    if (!taken) {
      if (captureEnded_ && !frames_.pending()) markFrontDrained();
      if (finished_) break;
      continue;
    }
    std::optional<drivers::Frame>& frame = taken->frame;
    const ImageView view = taken->view;
    if (forgetUser_.exchange(false)) front_->resetUser();
    const Timestamp stamp = frame->stamp();
    const auto orientation = orientationAt(stamp);
    std::optional<geo::SpaInput> site;
    if (settings_.site && settings_.clock) {
      geo::SpaInput in;
      in.utc = settings_.clock->utcAt(stamp);
      in.latitude_deg = settings_.site->latitude_deg;
      in.longitude_deg = settings_.site->longitude_deg;
      in.elevation_m = settings_.site->elevation_m;
      in.deltaT_s = geo::estimateDeltaT_s(in.utc.year, in.utc.month);
      site = in;
    }
    const drivers::FrameControls& c = frame->controls();
    FrontResult r = front_->process(view, stamp, frame->sequence(), orientation, site,
                                    {c.exposure_us, c.analogueGain, c.whiteBalance_K});
    if (snapshotWanted_.exchange(false)) {  // drawn from the frame's own picture, before its buffer goes back
      Snapshot shot{{}, stamp, frame->sequence(), snapshotCaption(r), {}};
      if (auto img = drawFrontSnapshot(view, r))
        shot.image = std::move(*img);
      else
        shot.error = img.error().message;
      publishSnapshot(false, std::move(shot));
    }
    frame->reset();  // the buffer goes back to the pool before the sink runs
    if (r.faceFound) ++faces_;
    beats_.setState(estimateId_, r.faceFound ? (r.front.valid ? "light" : "no-light") : "no-face");
    {
      Lock lock(stateMutex_);
      if (!orientation && sources_.imu) ++noOrientation_;
      latest_ = r;
      if (settings_.losslessFrames && sources_.back) {
        // A fast replay: keep within the lead of the back frames still to be drawn (their lights must stay held).
        if (!firstFront_) firstFront_ = stamp;
        auto behind = [&]() FL_REQUIRES(stateMutex_) {
          return stop_.load() || renderDone_ || stamp - backAsked_.value_or(*firstFront_) <= settings_.losslessBackLead;
        };
        while (!behind()) {
          (void)lightCv_.waitFor(lock, settings_.pollTimeout, behind);
          beats_.beat(estimateId_, drivers::monotonicNow());
        }
      }
      lights_.push(r);
      const UserLearner& u = front_->user();
      user_ = {u.stage(), u.shapeFrames(), u.faceFrames(), u.lastError()};
    }
    lightCv_.notifyAll();
    const std::uint64_t n = ++estimates_;
    if (sink_) sink_(r);
    beats_.beat(estimateId_, drivers::monotonicNow(), 1);
    if (settings_.stopAfterEstimates > 0 && n >= settings_.stopAfterEstimates) {
      finished_ = true;
      break;
    }
  }
  markFrontDrained();
}

void Daemon::publishSnapshot(bool back, Snapshot shot) {
  {
    Lock lock(stateMutex_);
    (back ? backSnapshot_ : snapshot_) = std::move(shot);
    ++(back ? backSnapshotSerial_ : snapshotSerial_);
  }
  snapshotCv_.notifyAll();
}

void Daemon::markFrontDrained() {
  // No more front estimates: a back frame waiting for one goes on without. Set under the lock the waiter checks
  // its predicate under, so the wake-up cannot fall between its check and its wait.
  if (frontDrained_) return;
  {
    Lock lock(stateMutex_);
    frontDrained_ = true;
  }
  lightCv_.notifyAll();
}

HealthVerdict Daemon::health(Timestamp now) const { return judge(beats_.snapshot(), now, settings_.heartbeatMaxAge); }

PanelState Daemon::panelState(Timestamp now) const {
  PanelState p;
  const HealthVerdict h = health(now);
  p.ready = ready();
  p.healthy = h.healthy;
  p.recording = recorder_.recording();
  {
    Lock lock(orientationMutex_);
    p.imuFaulty = !sources_.imu || imuFaultLatest_;
  }
  Lock lock(stateMutex_);
  p.fatal = fatal_.has_value();
  p.user = user_.stage;
  return p;
}

void Daemon::renderLoop() {
  auto stage = sources_.makeBackStage();  // on this thread: the output's EGL context is current here
  if (!stage || !*stage) {
    {
      Lock lock(stateMutex_);
      fatal_ = "back path: " + (stage ? std::string("no stage") : stage.error().message);
      events_.push_back(*fatal_);
      renderDone_ = true;  // a lossless front no longer waits for it
    }
    lightCv_.notifyAll();
    backFrames_.close();
    beats_.fail(renderId_, "failed");
    return;
  }
  {
    Lock lock(stateMutex_);
    backOutput_ = (*stage)->outputName();
  }
  cv::Mat decoded;
  while (!stop_) {
    std::optional<TakenFrame> taken = takeFrame(backFrames_, renderId_, backEnded_, decoded, true, true);
    if (!taken) {
      if (finished_) break;
      continue;
    }
    std::optional<drivers::Frame>& frame = taken->frame;
    const ImageView view = taken->view;
    // The front light at this frame's stamp (LightHold), copied out of the lock. A lossless replay first waits,
    // bounded, for the front to read past the stamp, so which light a frame gets does not depend on thread speed.
    std::optional<LightEstimate> light;
    std::optional<double> sunElevation;  // the ephemeris's, when the fusion found that light to be the sun
    std::optional<Vec3> shadedSun;       // the ephemeris's sun with a diffuse face light (HeldLight::shadedSun)
    Timestamp lightStamp;
    Duration lightAge{0};
    const char* why = "";
    {
      Lock lock(stateMutex_);
      if (settings_.losslessFrames && (!backAsked_ || frame->stamp() > *backAsked_)) {
        backAsked_ = frame->stamp();
        lightCv_.notifyAll();  // a front waiting for the back to catch up re-checks
      }
      if (settings_.losslessFrames)
        (void)lightCv_.waitFor(lock, settings_.losslessWait, [&]() FL_REQUIRES(stateMutex_) {
          return stop_.load() || frontDrained_.load() || lights_.covers(frame->stamp());
        });
      const LightHold::Pick pick = lights_.at(frame->stamp());
      if (pick.held) {
        light = pick.held->light;
        sunElevation = pick.held->sunElevation;
        shadedSun = pick.held->shadedSun;
        lightStamp = pick.held->stamp;
        lightAge = pick.age;
      }
      why = pick.why;
    }
    // The light was read in the front camera at its own stamp: turn it by the device's rotation since (a light fixed
    // in the world moves in a turning camera). Without the orientation at both stamps it is drawn as read.
    std::optional<double> turn_deg;
    if (light) {
      const auto then = orientationHeld(lightStamp);
      const auto now = then ? orientationHeld(frame->stamp()) : std::nullopt;
      if (then && now) {
        const Mat3 m = cameraTurnBetween(*then, *now, front_->settings().T_device_front.rotation());
        light = geo::rotateEstimate(*light, m);
        if (shadedSun) shadedSun = (m * *shadedSun).normalized();
        turn_deg = radToDeg(Eigen::AngleAxisd(m).angle());
      }
    }
    {
      Lock lock(stateMutex_);
      lastLightAge_ms_ = light ? std::optional<double>(ms(lightAge)) : std::nullopt;
      lastLightTurn_deg_ = turn_deg;
      lastLightWhy_ = light ? "" : why;
    }
    const bool capture = backSnapshotWanted_.exchange(false);
    if (capture) (*stage)->captureNext();
    const drivers::FrameControls& controls = frame->controls();
    const BackFrame in{view, frame->stamp(), frame->sequence(),
                       FrameExposure{controls.exposure_us, controls.analogueGain, controls.whiteBalance_K}, shadedSun};
    BackResult r = (*stage)->process(in, light ? &*light : nullptr, sunElevation);
    if (settings_.backLog) {
      std::optional<double> latency;
      if (r.presented && settings_.deliveredAt)
        if (const auto at = settings_.deliveredAt(r.stamp)) latency = ms(drivers::monotonicNow() - *at);
      settings_.backLog(backLogJson(r, front_->settings().T_device_back,
                                    light ? std::optional<double>(ms(lightAge)) : std::nullopt, latency));
    }
    frame->reset();
    if (capture) {
      Snapshot shot{std::move(r.drawn), r.stamp, r.sequence, backCaption(r), {}};
      r.drawn = cv::Mat();  // the status keeps the result, not the picture
      if (shot.image.empty()) shot.error = "the back frame was not drawn" + (r.note.empty() ? "" : ": " + r.note);
      publishSnapshot(true, std::move(shot));
    }
    if (r.presented) ++shown_;
    beats_.setState(renderId_, !r.presented ? "not-shown" : r.markerFound ? "drawing" : "no-marker");
    {
      Lock lock(stateMutex_);
      ++backRendered_;
      if (r.markerFound) ++markers_;
      latestBack_ = std::move(r);
    }
    beats_.beat(renderId_, drivers::monotonicNow(), 1);
  }
  {
    Lock lock(stateMutex_);
    renderDone_ = true;
  }
  lightCv_.notifyAll();
}  // the stage, its renderer and its EGL context go here, on the thread that made them

std::optional<BackResult> Daemon::latestBack() const {
  Lock lock(stateMutex_);
  return latestBack_;
}

std::optional<FrontResult> Daemon::latest() const {
  Lock lock(stateMutex_);
  return latest_;
}

std::string Daemon::statusJson() const {
  const Timestamp now = drivers::monotonicNow();
  const HealthVerdict h = health(now);
  json j{{"healthy", h.healthy}, {"status", h.status}, {"uptime_s", ms(now - startedAt_) / 1000.0}};
  j["finished"] = finished_.load();
  json workers = json::array();
  for (const WorkerBeat& w : beats_.snapshot())
    workers.push_back({{"name", w.name},
                       {"state", w.state},
                       {"items", w.items},
                       {"beats", w.beats},
                       {"age_ms", w.started ? ms(now - w.last) : -1.0}});
  j["workers"] = std::move(workers);
  j["scene_policy"] = front_->settings().scenePolicy.enabled ? "on" : "off";  // what frames leave out: their left_out
  j["preset"] = settings_.preset;  // the knobs the paths run with (quality_preset.hpp)
  j["estimates"] = estimates_.load();
  j["faces"] = faces_.load();
  j["front"] = {{"source", sources_.front ? sources_.front->name() : std::string("(none)")},
                {"format", sources_.front ? sources_.front->format().describe() : std::string()},
                {"stats", sources_.front ? statsJson(sources_.front->stats()) : json()},
                {"mailbox_dropped", frames_.dropped()}};
  {
    Lock lock(orientationMutex_);
    j["imu"] = {{"source", sources_.imu ? sources_.imu->describe() : std::string("(none)")},
                {"samples", imuSamples_},
                {"faults", imuFaults_},
                {"ahrs_refused", ahrsRefused_},
                {"aligned", ahrs_.aligned},
                {"initialising", ahrs_.diag.initialising},
                {"accel_rejections", ahrs_.diag.accelRejections},
                {"mag_rejections", ahrs_.diag.magRejections},
                {"gyro_bias_dps", vecJson(ahrs_.gyroBias_radps * (180.0 / kPi))}};
    if (!lastImuFault_.empty()) j["imu"]["last_fault"] = lastImuFault_;
    if (!settings_.imuUnavailable.empty()) j["imu"]["unavailable"] = settings_.imuUnavailable;
  }
  Lock lock(stateMutex_);
  j["user"] = {{"stage", UserLearner::stageName(user_.stage)},
               {"shape_frames", user_.shapeFrames},
               {"face_frames", user_.faceFrames}};
  if (!user_.lastError.empty()) j["user"]["last_error"] = user_.lastError;
  if (sources_.back) {
    j["back"] = {{"source", sources_.back->name()},
                 {"format", sources_.back->format().describe()},
                 {"stats", statsJson(sources_.back->stats())},
                 {"mailbox_dropped", backFrames_.dropped()},
                 {"output", backOutput_},
                 {"rendered", backRendered_},
                 {"with_marker", markers_},
                 {"shown", shown_.load()},
                 {"unreadable", backUnreadable_}};
    if (lastLightAge_ms_) {
      j["back"]["light_age_ms"] = *lastLightAge_ms_;
      if (lastLightTurn_deg_) j["back"]["light_turn_deg"] = *lastLightTurn_deg_;
    } else if (!lastLightWhy_.empty())
      j["back"]["light_missing"] = lastLightWhy_;
    if (latestBack_) j["back"]["latest"] = backJson(*latestBack_);
  }
  j["unreadable_frames"] = unreadable_;
  j["frames_without_orientation"] = noOrientation_;
  if (fatal_) j["fatal"] = *fatal_;
  j["events"] = json(std::vector<std::string>(events_.begin(), events_.end()));
  if (latest_) j["estimate"] = estimateJson(*latest_);
  if (auto rec = recorder_.status()) j["recording"] = recordingJson(*rec);
  return dumpJson(j);
}

namespace {

// Written beside (OpenCV picks the encoder by the extension), then renamed over the last one: a reader never sees
// half a PNG; one file per camera, so /run stays small. The JSON says where, or why not.
json writeSnapshot(const std::filesystem::path& dir, const std::string& camera, const cv::Mat& image, Timestamp stamp,
                   std::uint32_t sequence, const std::string& caption) {
  const std::filesystem::path file = dir / (camera + ".png"), part = dir / (camera + ".part.png");
  bool written = false;
  try {
    written = cv::imwrite(part.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 3});
  } catch (const cv::Exception&) {
  }
  std::error_code ec;
  if (written) std::filesystem::rename(part, file, ec);
  if (!written || ec) {
    std::filesystem::remove(part, ec);
    return json{{"error", "cannot write " + file.string()}};
  }
  return json{{"file", file.string()}, {"stamp_ns", stamp.sinceEpoch.count()},
              {"sequence", sequence},  {"width", image.cols},
              {"height", image.rows},  {"caption", caption}};
}

}  // namespace

std::string Daemon::snapshot() {
  if (settings_.snapshotDir.empty()) return dumpJson(json{{"error", "snapshots are off (facelightd --snapshot-dir)"}});
  const bool withBack = sources_.back != nullptr;
  std::optional<Snapshot> front, back;
  {
    Lock lock(stateMutex_);
    if (stop_) return dumpJson(json{{"error", "facelightd is stopping"}});
    const std::uint64_t frontBefore = snapshotSerial_, backBefore = backSnapshotSerial_;
    snapshotWanted_ = true;
    if (withBack) backSnapshotWanted_ = true;
    (void)snapshotCv_.waitFor(lock, settings_.snapshotWait, [&]() FL_REQUIRES(stateMutex_) {
      return stop_.load() || (snapshotSerial_ > frontBefore && (!withBack || backSnapshotSerial_ > backBefore));
    });
    if (snapshotSerial_ > frontBefore) front = snapshot_;
    if (withBack && backSnapshotSerial_ > backBefore) back = backSnapshot_;
  }
  const std::string waited = std::to_string(static_cast<long>(ms(settings_.snapshotWait))) + " ms";
  json reply = json::object();
  auto put = [&](const std::string& camera, const std::optional<Snapshot>& shot) {
    if (!shot)
      reply[camera] = {{"error", "no " + camera + " frame within " + waited + " (is the camera streaming?)"}};
    else if (!shot->error.empty())
      reply[camera] = {{"error", shot->error}};
    else
      reply[camera] =
          writeSnapshot(settings_.snapshotDir, camera, shot->image, shot->stamp, shot->sequence, shot->caption);
  };
  put("front", front);
  if (withBack) put("back", back);
  bool any = false;
  for (const auto& [camera, v] : reply.items()) any = any || v.contains("file");
  if (!any) return dumpJson(json{{"error", "no snapshot written"}, {"cameras", reply}});
  return dumpJson(reply);
}

std::string Daemon::record(std::string_view args) {
  const auto word = args.substr(0, args.find(' '));
  auto rest = word.size() < args.size() ? args.substr(word.size() + 1) : std::string_view();
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  while (!rest.empty() && rest.back() == ' ') rest.remove_suffix(1);
  if (word.empty()) {
    auto rec = recorder_.status();
    if (!rec) return dumpJson(json{{"recording", false}, {"enabled", recorder_.enabled()}});
    return dumpJson(recordingJson(*rec));
  }
  if (word == "stop") {
    auto done = recorder_.stop();
    return dumpJson(done ? recordingJson(*done) : json{{"error", done.error().message}});
  }
  if (word != "start") return dumpJson(json{{"error", "record: start [NAME] | stop | (nothing: the state)"}});
  if (stop_) return dumpJson(json{{"error", "facelightd is stopping"}});
  const Timestamp now = drivers::monotonicNow();
  std::string name(rest);
  json meta = settings_.recordingMetadata.is_object() ? settings_.recordingMetadata : json::object();
  meta["recorded_by"] = "facelightd";
  meta["started"] = {{"stamp_ns", now.sinceEpoch.count()}};
  if (settings_.clock) {
    // The anchor a replay needs for the sun: facelightd --replay-utc takes the UTC of the first frame.
    const std::string utc = geo::formatIso8601(settings_.clock->utcAt(now));
    meta["started"]["utc"] = utc;
    if (name.empty()) {
      std::string compact;
      for (char c : utc.substr(0, 19))
        if (c != '-' && c != ':') compact += c;
      name = "session-" + compact + "Z.flrec";
    }
  }
  if (name.empty()) name = "session-" + std::to_string(now.sinceEpoch.count()) + ".flrec";
  if (settings_.site)
    meta["site"] = {{"latitude_deg", settings_.site->latitude_deg},
                    {"longitude_deg", settings_.site->longitude_deg},
                    {"elevation_m", settings_.site->elevation_m}};
  auto file = recorder_.start(name, dumpJson(meta));
  if (!file) return dumpJson(json{{"error", file.error().message}});
  noteEvent("recording to " + *file);
  return dumpJson(json{{"recording", true}, {"file", *file}});
}

std::string Daemon::toggleRecording() {
  const auto rec = recorder_.status();
  return record(rec && rec->open ? "stop" : "start");
}

std::string Daemon::handleRequest(std::string_view request) {
  if (request == "status") return statusJson();
  if (request == "snapshot") return snapshot();
  if (request == "record" || request.starts_with("record "))
    return record(request.substr(std::min<std::size_t>(7, request.size())));
  if (request == "ping") return dumpJson(json{{"pong", true}});
  if (request == "light") {
    auto l = latest();
    return dumpJson(l ? estimateJson(*l) : json{{"error", "no estimate yet"}});
  }
  return dumpJson(json{{"error", "unknown request '" + std::string(request.substr(0, 64)) +
                                     "'; requests: status, light, ping, snapshot, record [start [NAME] | stop]"}});
}

}  // namespace facelight::daemon
