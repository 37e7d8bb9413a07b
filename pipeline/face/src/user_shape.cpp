#include "facelight/face/user_shape.hpp"

#include <algorithm>
#include <cmath>

#include "facelight/face/detector.hpp"
#include "facelight/face/pose.hpp"

namespace facelight::face {

bool UserShape::add(const FaceObservation& face) {
  if (face.landmarks.size() != 68 || !(face.scale > 0) || !std::isfinite(face.scale) || !std::isfinite(face.roll) ||
      !face.offset.allFinite())
    return false;
  const YawPitchRoll a = yawPitchRoll(face.R_cam_head);
  const double maxTurn = degToRad(s_.maxTurn_deg);
  if (!(std::abs(a.yaw) <= maxTurn && std::abs(a.pitch) <= maxTurn)) return false;
  const double c = std::cos(face.roll), sn = std::sin(face.roll);
  std::vector<Vec2> crop;
  crop.reserve(68);
  for (const Vec2& p : face.landmarks) {
    if (!p.allFinite()) return false;
    const Vec2 d = (p - face.offset) / face.scale;
    crop.emplace_back(c * d.x() + sn * d.y(), -sn * d.x() + c * d.y());  // Rot(−roll)
  }
  kept_.push_back(std::move(crop));
  while (static_cast<int>(kept_.size()) > std::max(1, s_.window)) kept_.pop_front();
  return true;
}

std::optional<std::vector<Vec2>> UserShape::shape() const {
  if (kept_.empty() || static_cast<int>(kept_.size()) < std::max(1, s_.minFrames)) return std::nullopt;
  auto med = medianLandmarks({kept_.begin(), kept_.end()});  // every kept frame has 68 points: cannot fail
  if (!med) return std::nullopt;
  return std::move(*med);
}

}  // namespace facelight::face
