#pragma once
// Per-unit IMU calibration: gyro bias at rest, hard- and soft-iron magnetometer correction, accelerometer offset
// and scale, and their text form (a small JSON file per unit; the format is documented at serializeCalibration).
// Pure: fitting and (de)serialisation work on values and strings; reading and writing the file is the caller's.
//
// Models (Fusion README, "magnetometer calibration"; NXP AN4246 §2): m_corrected = S (m_raw − h) with h the
// hard-iron offset and S the symmetric soft-iron matrix; a_corrected = A (a_raw − o) likewise.
// Fits:
//  * sphere (hard iron only): least squares on |m|² = 2 h·m + c, h from θ, B² = c + |h|² (Fusion FusionHardIron);
//  * ellipsoid (hard + soft): the general quadric x'Mx + 2v'x = 1 by least squares (9 unknowns, QR with column
//    pivoting, rank checked), centre h = −M⁻¹v, S = B·sqrt(M / (1 + h'Mh)) as the symmetric square root (eigen-
//    decomposition), which fixes the rotation ambiguity; M must be positive definite (else: not an ellipsoid).
// Both refuse samples that do not cover enough directions. Turned about one axis only, the samples lie on a ring:
// exact, it is rank-deficient, but with sensor noise the fit is full rank and puts the centre anywhere along the
// ring's axis (tens of µT off) with a residual as small as the noise, so a bad calibration would look good. The
// coverage sqrt(λmin/λmax) of the samples' scatter (1: a whole sphere, 0.5: a hemisphere, ~noise/radius: a ring) is
// checked before fitting and reported with the fit (tests/stability, magnetometer rows).
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"

namespace facelight::motion {

/// Gyro bias from samples taken at rest: mean, rejected when the spread says the unit moved.
class GyroBiasCalibrator {
 public:
  void add(const Vec3& gyro_radps);
  /// Needs at least minSamples; fails when any axis' standard deviation exceeds maxStd_radps.
  [[nodiscard]] Result<Vec3> result(std::size_t minSamples = 200, double maxStd_radps = degToRad(0.5)) const;
  [[nodiscard]] std::size_t count() const { return n_; }

 private:
  std::size_t n_ = 0;
  Vec3 mean_{0, 0, 0};
  Vec3 m2_{0, 0, 0};  // Welford
};

struct SphereFit {
  Vec3 centre{0, 0, 0};
  double radius = 0;
  double rmsResidual = 0;  ///< rms of |x − centre| − radius
  double coverage = 0;     ///< sqrt(λmin/λmax) of the samples' scatter: 1 a sphere, 0.5 a hemisphere, 0 a ring
};
struct EllipsoidFit {
  Vec3 centre{0, 0, 0};
  Mat3 correction = Mat3::Identity();  ///< S: |S (x − centre)| ≈ radius
  double radius = 0;                   ///< the geometric-mean radius (det-preserving) unless a reference was given
  double rmsResidual = 0;              ///< rms of |S (x − centre)| − radius
  double coverage = 0;                 ///< as SphereFit::coverage
};

/// The least coverage the fits accept by default: the thinnest spread of the samples a quarter of their widest (a
/// hemisphere gives 0.5; a ring turned with a uniform ±10° wobble about 0.14).
inline constexpr double kMinMagCoverage = 0.25;

/// Errors: fewer than 4 points, a non-finite one, coverage below minCoverage, degenerate points.
[[nodiscard]] Result<SphereFit> fitSphere(std::span<const Vec3> points, double minCoverage = kMinMagCoverage);
/// radius: the corrected sphere's radius (the local field strength, or g); nullopt keeps the fitted mean radius.
[[nodiscard]] Result<EllipsoidFit> fitEllipsoid(std::span<const Vec3> points, std::optional<double> radius = {},
                                                double minCoverage = kMinMagCoverage);

struct UnitCalibration {
  std::string unitId;  ///< the unit's serial
  Vec3 gyroBias_radps{0, 0, 0};
  Vec3 accelOffset_mps2{0, 0, 0};
  Mat3 accelCorrection = Mat3::Identity();
  Vec3 magHardIron_uT{0, 0, 0};
  Mat3 magSoftIron = Mat3::Identity();
  double fieldStrength_uT = 0;  ///< field strength at calibration (0: unknown)
};

/// Corrected copy of a sample.
[[nodiscard]] ImuSample applyCalibration(const ImuSample& raw, const UnitCalibration& cal);

/// JSON text, format version 1:
/// { "format": "facelight-imu-calibration", "version": 1, "unit_id": "...",
///   "gyro_bias_radps": [x,y,z], "accel_offset_mps2": [x,y,z], "accel_correction": [[...],[...],[...]],
///   "mag_hard_iron_uT": [x,y,z], "mag_soft_iron": [[...],[...],[...]], "field_strength_uT": B }
[[nodiscard]] std::string serializeCalibration(const UnitCalibration& cal);
/// `source` names the file in messages; errors name the key and why.
[[nodiscard]] Result<UnitCalibration> parseCalibration(std::string_view text, const std::string& source);

}  // namespace facelight::motion
