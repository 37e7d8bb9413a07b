#include "facelight/daemon/light_hold.hpp"

#include <algorithm>

#include "facelight/daemon/front_path.hpp"

namespace facelight::daemon {

void LightHold::push(const FrontResult& r) {
  std::optional<double> sunElevation;
  if (r.faceFound && r.sun && r.sun->verdict == geo::SunVerdict::Agrees)
    sunElevation = elevationFromEnu(r.sun->astronomical);
  // Once the compass is checked against the sun (FrontPath::updateUnitLight), the back path draws the ephemeris's sun
  // through the corrected heading: it replaces the face's strongest light. Its elevation is already the ephemeris's
  // above the IMU's horizon, so none is imposed again in the marker's frame (whose tilt, from the tag's pose, is
  // less sure than gravity's: 0.4° median on the field session).
  if (r.unitSource == FrontResult::UnitSource::EphemerisHeading && r.unitLightFront && r.front.valid &&
      !r.front.lights.empty()) {
    LightEstimate light = r.front;
    light.lights.front().direction = *r.unitLightFront;
    push(r.stamp, r.faceFound, light, std::nullopt);
    return;
  }
  push(r.stamp, r.faceFound, r.front, sunElevation, r.ephemerisSunFront);
}

void LightHold::push(Timestamp stamp, bool faceFound, const LightEstimate& light, std::optional<double> sunElevation,
                     std::optional<Vec3> shadedSun) {
  if (newest_ && stamp < *newest_) held_.clear(), diffuseSince_.reset();
  newest_ = stamp;
  if (!faceFound || !light.valid) return;  // the estimator read nothing here: the last reading stands
  auto diffuse = [this](const LightEstimate& e) {
    return e.overcast || e.lights.empty() || !(e.lights.front().confidence >= s_.minConfidence);
  };
  if (!diffuse(light)) {
    diffuseSince_.reset();
    shadedSun.reset();  // the face's own light is drawn
  } else if (!held_.empty() && !diffuse(held_.back().light)) {
    // A change from a directional light to none: held once it has lasted (the directional one stands meanwhile).
    if (!diffuseSince_) diffuseSince_ = stamp;
    if (stamp - *diffuseSince_ < s_.diffuseAfter) return;
  }
  held_.push_back({stamp, light, sunElevation, shadedSun});
  while (held_.size() > std::max<std::size_t>(s_.capacity, 1)) held_.pop_front();
}

Mat3 cameraTurnBetween(const Quat& R_world_device_then, const Quat& R_world_device_now, const Mat3& R_device_camera) {
  const Mat3 deviceTurn =
      (R_world_device_now.normalized().conjugate() * R_world_device_then.normalized()).toRotationMatrix();
  return R_device_camera.transpose() * deviceTurn * R_device_camera;
}

LightHold::Pick LightHold::at(Timestamp t) const {
  Pick p;
  // The newest face frame stamped at or before t + tolerance (the deque is in stamp order: search from the back).
  for (auto it = held_.rbegin(); it != held_.rend(); ++it) {
    if (it->stamp > t + s_.tolerance) continue;
    p.age = t - it->stamp;
    if (p.age > s_.hold) {
      p.why = "no face light for longer than the hold";
      return p;
    }
    p.held = &*it;
    return p;
  }
  p.why = held_.empty() ? "no face light yet" : "no face light before this frame";
  return p;
}

}  // namespace facelight::daemon
