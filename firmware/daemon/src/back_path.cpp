#include "facelight/daemon/back_path.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>

#include "facelight/render/scene_presets.hpp"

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

BackResult BackPath::process(const ImageView& frame, Timestamp stamp, std::uint32_t sequence,
                             const LightEstimate* front, std::optional<double> sunElevation) {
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
  if (r.markerFound && front && front->valid && !front->lights.empty() && !front->overcast &&
      front->lights.front().confidence >= settings_.minConfidence) {
    const Mat3 R_back_front = settings_.T_device_back.linear().transpose() * settings_.T_device_front.linear();
    const Mat3 R_marker_back = r.marker->T_backcam_marker.linear().transpose();
    sun = (R_marker_back * R_back_front * front->lights.front().direction).normalized();
    const double horizontal = std::hypot(sun->x(), sun->y());
    if (sunElevation && std::isfinite(*sunElevation) && horizontal > 1e-6) {
      const double el = std::clamp(*sunElevation, -kPi / 2, kPi / 2);
      sun = Vec3(sun->x() / horizontal * std::cos(el), sun->y() / horizontal * std::cos(el), std::sin(el));
      r.ephemeris = true;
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
      renderer_->setToneMapping(toneMapping(*light));
      lastSun_ = sun;
      lightSet_ = true;
    } else {
      r.note = "sky: " + (light ? std::string("rejected by the renderer") : light.error().message);
    }
  }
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
