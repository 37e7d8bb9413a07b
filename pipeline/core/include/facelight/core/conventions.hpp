#pragma once
// facelight conventions, written once (DESIGN.md §3). Every other folder includes this header rather than
// restating a frame, a unit or an index. Tested in tests/core/conventions_test.cpp.
//
// Time     : std::chrono on CLOCK_MONOTONIC, carried as `Timestamp` (nanoseconds since the monotonic epoch).
//            Values that cross a thread carry the timestamp of the sensor sample they came from.
// Camera   : OpenCV convention, x right, y down, z forward (out of the lens into the scene). Pixels: (u, v) with
//            u along x, v along y, origin at the centre of the top-left pixel.
// Light    : directions are unit vectors pointing *towards* the light.
// World    : ENU (x east, y north, z up). Sun azimuth is degrees clockwise from true north and zenith degrees
//            from up, at the I/O edge only; radians everywhere inside.
// SH       : real, orthonormal spherical harmonics, index i = l(l+1)+m, bands 0..L hold (L+1)^2 coefficients.
//            The Condon–Shortley phase IS included (as google/spherical-harmonics and Filament):
//            Y_1,-1 = -sqrt(3/4π) y, Y_1,0 = sqrt(3/4π) z, Y_1,1 = -sqrt(3/4π) x.
//            Tables made without it (Ramamoorthi–Hanrahan 2001) are converted at the edge by flipping odd-m terms.
// Extrinsics: T_a_b maps points expressed in frame b into frame a (p_a = T_a_b * p_b).
// Units    : in names or comments (exposure_us, tagSize_m, ...). Angles in radians unless the name ends in _deg.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace facelight {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using Iso3 = Eigen::Isometry3d;

/// A sample time on CLOCK_MONOTONIC, in nanoseconds. Drivers stamp it; pure code only receives it.
using Duration = std::chrono::nanoseconds;
struct Timestamp {
  Duration sinceEpoch{0};
  friend constexpr auto operator<=>(const Timestamp&, const Timestamp&) = default;
  constexpr Duration operator-(const Timestamp& o) const { return sinceEpoch - o.sinceEpoch; }
  constexpr Timestamp operator+(Duration d) const { return Timestamp{sinceEpoch + d}; }
  [[nodiscard]] constexpr double seconds() const { return std::chrono::duration<double>(sinceEpoch).count(); }
};

inline constexpr double kPi = std::numbers::pi;
[[nodiscard]] constexpr double degToRad(double deg) { return deg * (kPi / 180.0); }
[[nodiscard]] constexpr double radToDeg(double rad) { return rad * (180.0 / kPi); }

// ---- spherical harmonics index ----------------------------------------------------------------
[[nodiscard]] constexpr int shIndex(int l, int m) { return l * (l + 1) + m; }
[[nodiscard]] constexpr int shCount(int maxBand) { return (maxBand + 1) * (maxBand + 1); }

// ---- angles between unit vectors, without acos's loss of precision near 0 and π -----------------
/// Angle in radians between two (not necessarily unit) non-zero vectors: atan2(|a×b|, a·b).
[[nodiscard]] inline double angleBetween(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// ---- robust weights ----------------------------------------------------------------------------------
/// Tukey's biweight for a residual in units of its cut-off c: (1 − u²)² for |u| < 1, else 0.
[[nodiscard]] inline double tukeyBiweight(double u) { return std::abs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0.0; }

// ---- the I/O-edge spherical conventions -------------------------------------------------------
/// Sun/light direction in ENU from azimuth (clockwise from north) and zenith (from up), both radians.
[[nodiscard]] inline Vec3 enuFromAzimuthZenith(double azimuth, double zenith) {
  const double s = std::sin(zenith);
  return {s * std::sin(azimuth), s * std::cos(azimuth), std::cos(zenith)};
}
struct AzimuthZenith {
  double azimuth = 0;  ///< radians in [0, 2π), clockwise from north; 0 when the direction is vertical
  double zenith = 0;   ///< radians in [0, π]
};
[[nodiscard]] AzimuthZenith azimuthZenithFromEnu(const Vec3& d);
/// Elevation above the horizon (radians, [−π/2, π/2]) of an ENU direction (not necessarily unit).
[[nodiscard]] inline double elevationFromEnu(const Vec3& d) { return std::atan2(d.z(), std::hypot(d.x(), d.y())); }

/// Yale-B style light angles, in the *front camera* frame: azimuth positive towards the camera's −x (the subject's
/// right, which the image shows on its LEFT: measured on yaleB01, A+070 makes the image's left half 8x brighter than
/// its right), elevation positive up (−y). Azimuth 0, elevation 0 points at the camera (−z).
[[nodiscard]] inline Vec3 cameraFromAzimuthElevation(double azimuth, double elevation) {
  const double c = std::cos(elevation);
  return {-c * std::sin(azimuth), -std::sin(elevation), -c * std::cos(azimuth)};
}
struct AzimuthElevation {
  double azimuth = 0;    ///< radians in (−π, π]
  double elevation = 0;  ///< radians in [−π/2, π/2]
};
[[nodiscard]] AzimuthElevation azimuthElevationFromCamera(const Vec3& d);

}  // namespace facelight
