#include "facelight/core/conventions.hpp"

namespace facelight {

AzimuthZenith azimuthZenithFromEnu(const Vec3& d) {
  const double horiz = std::hypot(d.x(), d.y());
  AzimuthZenith out;
  out.zenith = std::atan2(horiz, d.z());
  if (horiz > 0) {
    double az = std::atan2(d.x(), d.y());
    if (az < 0) az += 2 * kPi;
    if (az >= 2 * kPi) az = 0;  // -0 rounding
    out.azimuth = az;
  }
  return out;
}

AzimuthElevation azimuthElevationFromCamera(const Vec3& d) {
  AzimuthElevation out;
  const double horiz = std::hypot(d.x(), d.z());
  out.elevation = std::atan2(-d.y(), horiz);
  out.azimuth = horiz > 0 ? std::atan2(-d.x(), -d.z()) : 0.0;
  return out;
}

}  // namespace facelight
