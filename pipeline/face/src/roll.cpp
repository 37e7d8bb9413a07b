#include "facelight/face/roll.hpp"

#include <cmath>

namespace facelight::face {

double thesisRoll(const Vec2& rightEye, const Vec2& leftEye, const Vec2& faceCentre) {
  const Vec2& pr = rightEye;
  const Vec2& pl = leftEye;
  const Vec2& pc = faceCentre;
  if (pr.x() > pc.x() && pl.x() < pc.x()) return std::atan2(pr.y() - pl.y(), pr.x() - pl.x());
  if (pr.x() < pc.x() && pl.x() > pc.x()) return std::atan2(pl.y() - pr.y(), pl.x() - pr.x());
  return 0.0;
}

}  // namespace facelight::face
