#include "facelight/daemon/back_path.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>

#include "facelight/photometry/colour.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sky.hpp"

namespace facelight::daemon {

BackPath::~BackPath() = default;

Result<std::unique_ptr<BackPath>> BackPath::create(BackPathSettings settings, std::unique_ptr<output::Output> out) {
  if (!out) return makeError("back path: no output");
  if (Status s = settings.camera.validate(); !s) return makeError("back path: camera: " + s.error().message);
  std::unique_ptr<BackPath> p(new BackPath);
  p->settings_ = std::move(settings);
  p->output_ = std::move(out);
  auto det = tracking::AprilTagDetector::create(p->settings_.detector);
  if (!det) return makeError("back path: " + det.error().message);
  p->detector_ = std::make_unique<tracking::AprilTagDetector>(std::move(*det));
  auto tracker = tracking::MarkerTracker::create(p->settings_.layout, p->settings_.camera, p->settings_.tracker);
  if (!tracker) return makeError("back path: " + tracker.error().message);
  p->tracker_.emplace(std::move(*tracker));
  auto cells = markerCellTemplate(p->settings_.layout);
  if (!cells) return makeError("back path: " + cells.error().message);
  p->cells_ = std::move(*cells);
  if (Status s = p->settings_.print.validate(); !s) return makeError("back path: " + s.error().message);
  if (Status s = p->settings_.whiteBalance.validate(); !s)
    return makeError("back path: white balance: " + s.error().message);
  if (p->settings_.levelWindow < 1 || p->settings_.levelWindow > 301)
    return makeError("back path: levelWindow must be 1 to 301 frames");
  const std::vector<std::string> names =
      p->settings_.finds.empty() ? std::vector<std::string>{p->settings_.model} : p->settings_.finds;
  for (const auto& name : names) {
    gl::DemoScene scene;
    scene.model = name;
    scene.bakeBand = p->settings_.bakeBand;
    scene.bakeSamples = p->settings_.bakeSamples;
    auto find = gl::demoFind(scene);
    if (!find) return makeError("back path: model '" + name + "': " + find.error().message);
    for (const auto& note : find->notes)
      std::fprintf(stderr, "facelightd: find '%s': %s\n", name.c_str(), note.c_str());
    Find f;
    f.asset = std::move(find->asset);
    // A find.toml carries its own pose; a site model or a .flprt stands at T_marker_object.
    f.T_marker_object = name.ends_with(".toml") ? find->T_marker_object : p->settings_.T_marker_object;
    p->finds_.push_back(std::move(f));
  }
  if (Status s = p->output_->beginFrame(); !s) return makeError("back path: " + s.error().message);
  auto r = gl::Renderer::create(p->output_->width(), p->output_->height(), p->settings_.renderer);
  if (!r) return makeError("back path: " + r.error().message);
  p->renderer_ = std::move(*r);
  for (auto& f : p->finds_) {
    auto id = p->renderer_->addObject(f.asset);
    if (!id) return makeError("back path: " + id.error().message);
    f.object = *id;
    p->renderer_->setObjectPose(f.object, f.T_marker_object);
  }
  return p;
}

gl::ToneMapping BackPath::toneMapping(const gl::SceneLight& light) const {
  if (finds_.size() == 1) return gl::estimateToneMapping(finds_[0].asset, finds_[0].T_marker_object, light);
  // Several finds, one global operator: the log-average over all of them (each find's, weighted by its vertices).
  gl::ToneMapping t;
  double sumLog = 0, weight = 0;
  for (const auto& f : finds_) {
    const gl::ToneMapping one = gl::estimateToneMapping(f.asset, f.T_marker_object, light);
    const auto w = static_cast<double>(std::max<std::size_t>(f.asset.mesh.vertexCount(), 1));
    sumLog += w * std::log(one.logAverage);
    weight += w;
    t.key = one.key;
  }
  t.logAverage = std::exp(sumLog / weight);
  return t;
}

namespace {

// The sky's irradiance on the ground (z up) per channel, the light's units (klux), ≥ 0.
Vec3 skyOnGround(const gl::SceneLight& l) {
  if (l.sky.band() < 0) return Vec3::Zero();
  Vec3 e;
  for (int c = 0; c < 3; ++c)
    e[c] = std::max(0.0, sh::evalIrradiance(l.sky.channel[static_cast<std::size_t>(c)], Vec3(0, 0, 1)));
  return e;
}

}  // namespace

BackPath::MarkerReading BackPath::readMarker(const BackFrame& f, BackResult& r) {
  BackPhotometry& p = r.photometry;
  MarkerReading out;
  // The frame's exposure, if the camera's response and the frame's controls say it.
  const CameraPhotometry& cam = settings_.photometry;
  if (!cam.encoding) {
    out.why = cam.unknownWhy.empty() ? "the back camera's response is unknown" : cam.unknownWhy;
  } else if (cam.encoding->response.kind() == photometry::ResponseKind::Table) {
    out.why = "the back camera's tabulated response is not drawn by the GPU (only srgb, linear, gamma)";
  } else {
    auto e = photometry::exposureFromControls(f.exposure.exposure_us, f.exposure.analogueGain, 1.0, cam.fNumber, true);
    if (e)
      out.exposure = *e;
    else
      out.why = "the back frame's exposure: " + e.error().message;
  }
  if (out.exposure) {
    auto s = photometry::signalPerLuminance(*out.exposure, cam.calibration);
    if (s) {
      out.k = *s;
    } else {
      out.why = "the back frame's exposure: " + s.error().message;
      out.exposure.reset();
    }
  }
  // The marker's cells: the ground's illuminance this frame, through the same exposure.
  if (out.exposure) {
    const auto cells = sampleMarkerCells(f.view, settings_.camera, r.marker->T_backcam_marker, cells_);
    auto m = photometry::markerIlluminance(cells, *cam.encoding, *out.exposure, cam.calibration, settings_.whiteBalance,
                                           settings_.print);
    if (m) {
      p.groundLux = m->luminous_lux;
      p.groundLuxSigma = m->sigma_lux;
      // The cells' RGB is the camera's with its white balance divided out: un-balanced already (gains 1 here).
      if (auto cct = photometry::cctOfCameraRgb_K(m->illuminance_lux, photometry::WhiteBalanceGains{});
          cct && cct->inRange)
        p.groundCct_K = cct->cct_K;
      Vec3 logE;
      for (int c = 0; c < 3; ++c) logE[c] = std::log(std::max(m->illuminance_lux[c], 1e-6));
      recentLogE_.push_back(logE);
      while (static_cast<int>(recentLogE_.size()) > settings_.levelWindow) recentLogE_.pop_front();
    } else {
      p.groundWhy = m.error().message;
    }
  } else {
    p.groundWhy = out.why;
  }
  // The ground's light: the median of the recent readings per channel (a blurred or half-hidden marker's outlier
  // does not move it; a step of the light is followed after half the window).
  if (!recentLogE_.empty()) {
    Vec3 med;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> v;
      for (const Vec3& e : recentLogE_) v.push_back(e[c]);
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      med[c] = std::exp(v[v.size() / 2]);
    }
    out.measured_lux = med;
  }
  return out;
}

void BackPath::expose(const MarkerReading& reading, BackResult& r) {
  BackPhotometry& p = r.photometry;
  const Vec3 sky = skyOnGround(light_);
  const Vec3 sun =
      light_.sunEnabled ? Vec3(light_.sunIrradiance * std::max(light_.sunDirection.z(), 0.0)) : Vec3(Vec3::Zero());
  const Vec3 model = sun + sky;  // the model's illuminance on the ground, klux
  p.shadowRatio = light_.sunEnabled && light_.sunShadows && sky::luminanceOf(model) > 0
                      ? sky::luminanceOf(sky) / sky::luminanceOf(model)
                      : 1.0;
  const CameraPhotometry& cam = settings_.photometry;
  const std::optional<photometry::Exposure>& exposure = reading.exposure;
  const std::string& why = reading.why;
  const double k = reading.k;
  // Over the model's own level.
  const std::optional<Vec3>& measured = reading.measured_lux;
  Vec3 level(1, 1, 1);
  if (measured && sky::luminanceOf(model) > 0)
    for (int c = 0; c < 3; ++c) level[c] = (*measured)[c] / (1000 * std::max(model[c], 1e-9));
  const double Y = sky::luminanceOf(model) > 0 ? sky::luminanceOf(level.cwiseProduct(model)) / sky::luminanceOf(model)
                                               : sky::luminanceOf(level);
  // The colour of the level: kept within a factor 2 of its luminance (a reading that far off is not the sky's).
  for (int c = 0; c < 3; ++c) level[c] = std::clamp(level[c], 0.5 * Y, 2.0 * Y);
  p.levelSource = measured && sky::luminanceOf(model) > 0 ? "marker" : "clear-sky model";
  p.levelScale = Y;
  p.sunLux = light_.sunEnabled ? 1000 * Y * sky::luminanceOf(light_.sunIrradiance) : 0.0;
  p.skyLux = 1000 * Y * sky::luminanceOf(sky);
  gl::ToneMapping t = reinhard_;
  if (exposure) {
    gl::CameraMapping m;
    m.signalPerRadiance = k * 1000 * Y;  // the light's kcd/m² → cd/m², at the marker's level
    m.whiteBalance = settings_.whiteBalance.asVector().cwiseProduct(level / Y);
    m.srgb = cam.encoding->response.kind() == photometry::ResponseKind::Srgb;
    m.gamma =
        cam.encoding->response.kind() == photometry::ResponseKind::Gamma ? cam.encoding->response.gammaValue() : 1.0;
    t.camera = m;
    p.display = "camera";
    p.signalPerLuminance = k;
  } else {
    p.display = "reinhard";
    p.displayWhy = why;
  }
  renderer_->setToneMapping(t);
}

BackResult BackPath::process(const BackFrame& in, const LightEstimate* front, std::optional<double> sunElevation) {
  const ImageView& frame = in.view;
  const Timestamp stamp = in.stamp;
  const std::uint32_t sequence = in.sequence;
  const auto threadCpuMs = [] {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = threadCpuMs();
  BackResult r;
  r.stamp = stamp;
  r.sequence = sequence;
  auto finish = [&]() -> BackResult {
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.cpuMs = threadCpuMs() - cpu0;
    return r;
  };
  if (Status s = output_->beginFrame(); !s) {
    r.note = "output: " + s.error().message;
    return finish();
  }
  // The marker.
  auto dets = detector_->detect(frame, stamp);
  if (dets) {
    auto pose = tracker_->track(*dets);
    if (pose) {
      r.markerFound = true;
      r.marker = *pose;
    } else {
      r.note = "marker: " + pose.error().message;
    }
  } else {
    r.note = "marker: " + dets.error().message;
  }
  for (const auto& f : finds_) renderer_->setObjectVisible(f.object, r.markerFound);
  // The light in the marker frame (only with a marker: its pose is the rotation into the ground frame).
  std::optional<Vec3> sun;
  // A front-camera direction in the marker frame: through the board's mounts and the tag's pose.
  const auto inMarker = [&](const Vec3& front_dir) {
    const Mat3 R_back_front = settings_.T_device_back.linear().transpose() * settings_.T_device_front.linear();
    return Vec3((r.marker->T_backcam_marker.linear().transpose() * R_back_front * front_dir).normalized());
  };
  if (r.markerFound && front && front->valid && !front->lights.empty() && !front->overcast &&
      front->lights.front().confidence >= settings_.minConfidence) {
    sun = inMarker(front->lights.front().direction);
    const double horizontal = std::hypot(sun->x(), sun->y());
    if (sunElevation && std::isfinite(*sunElevation) && horizontal > 1e-6) {
      const double el = std::clamp(*sunElevation, -kPi / 2, kPi / 2);
      sun = Vec3(sun->x() / horizontal * std::cos(el), sun->y() / horizontal * std::cos(el), std::sin(el));
      r.ephemeris = true;
    }
  }
  std::optional<MarkerReading> reading;
  if (r.markerFound) reading = readMarker(in, r);
  // A shaded face under a sunny ground (a tarp, a hat's brim): the face reads diffuse light, the marker reads more
  // than the sky alone gives. With the ephemeris's sun through the checked compass, draw it where the marker's
  // reading is nearer (in log) the clear sky's sun-plus-sky than its sky alone.
  if (r.markerFound && !sun && in.shadedSunFront && reading->measured_lux) {
    const Vec3 sunM = inMarker(*in.shadedSunFront);
    if (sunM.z() > 0) {
      // The clear sky's light on the ground there: projected again only once the sun has moved by a degree (a
      // projection is ~0.5 ms; the sun stands still in the marker frame but for the pose's jitter).
      if (!shadedModel_ || angleBetween(shadedModel_->sun, sunM) > degToRad(1.0)) {
        gl::SkyLightOptions so;
        so.sunDirection = sunM;
        so.turbidity = settings_.turbidity;
        if (auto clear = gl::skyLight(so)) {
          const double skyOnly = sky::luminanceOf(skyOnGround(*clear));
          shadedModel_ = ShadedSunModel{sunM, skyOnly, skyOnly + sky::luminanceOf(clear->sunIrradiance) * sunM.z()};
        } else {
          shadedModel_.reset();
        }
      }
      if (shadedModel_) {
        const double measured = sky::luminanceOf(*reading->measured_lux) / 1000;  // klux, the model's unit
        r.shadedSunTest = measured / std::sqrt(std::max(shadedModel_->skyOnly * shadedModel_->withSun, 1e-12));
        if (r.shadedSunTest >= 1) {
          sun = sunM;
          r.ephemeris = true;
          r.sunFromMarker = true;
        }
      }
    }
  }
  if (r.markerFound && !sun)
    r.note = front ? "no confident face light: drawn under the overcast sky" : "no face light: overcast sky";
  // What this frame needs (scene/scene_policy.hpp).
  scene::BackFacts facts;
  facts.marker = r.markerFound;
  facts.light = sun ? scene::BackLight::Sun : front ? scene::BackLight::Diffuse : scene::BackLight::None;
  facts.lightKindChanged = !lightSet_ || sun.has_value() != lastSun_.has_value();
  facts.lightMoved_deg = sun && lastSun_ ? radToDeg(angleBetween(*sun, *lastSun_)) : 0.0;
  const scene::BackPlan plan = scene::planBack(facts, settings_.scenePolicy);
  renderer_->setReuseShadowMap(plan.reuseShadowMap);
  r.leftOut = plan.leftOut;
  if (r.markerFound && plan.reprojectSky) {
    gl::SkyLightOptions so;
    so.sunDirection = sun.value_or(Vec3(0, 0, 1));
    so.overcast = !sun;
    so.turbidity = settings_.turbidity;
    auto light = gl::skyLight(so);
    if (light && renderer_->setLight(*light).ok()) {
      light_ = *light;
      reinhard_ = toneMapping(*light);
      lastSun_ = sun;
      lightSet_ = true;
    } else {
      r.note = "sky: " + (light ? std::string("rejected by the renderer") : light.error().message);
    }
  }
  if (r.markerFound && lightSet_) expose(*reading, r);
  r.sunLit = sun.has_value() && lastSun_.has_value();
  if (r.sunLit) r.sunMarker = *lastSun_;
  if (r.markerFound) {
    gl::Camera cam;
    cam.fx = settings_.camera.fx;
    cam.fy = settings_.camera.fy;
    cam.cx = settings_.camera.cx;
    cam.cy = settings_.camera.cy;
    cam.width = settings_.camera.width;
    cam.height = settings_.camera.height;
    cam.T_camera_world = r.marker->T_backcam_marker;
    renderer_->setCamera(cam);
  }
  if (Status s = renderer_->setBackground(frame); !s) {
    r.note = "background: " + s.error().message;
    return finish();
  }
  if (Status s = renderer_->render(output_->drawFramebuffer()); !s) {
    r.note = "render: " + s.error().message;
    return finish();
  }
  if (captureNext_) {  // before present(): after a KMS flip the drawn buffer is undefined
    captureNext_ = false;
    if (auto f = output_->readDrawn()) {
      const cv::Mat rgba(f->height, f->width, CV_8UC4, f->pixels.data());
      cv::cvtColor(rgba, r.drawn, cv::COLOR_RGBA2BGR);
    } else {
      r.note = "snapshot: " + f.error().message;
    }
  }
  if (Status s = output_->present(); !s) {
    r.note = "present: " + s.error().message;
    return finish();
  }
  r.presented = true;
  return finish();
}

}  // namespace facelight::daemon
