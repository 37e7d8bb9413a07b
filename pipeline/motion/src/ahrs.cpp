#include "facelight/motion/ahrs.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "facelight/core/motion_truth.hpp"

namespace facelight::motion {

namespace {

const Vec3 kUp(0, 0, 1);

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

/// Magnetic east in the (true-north) world frame: north_mag = (sin D, cos D, 0), east = north × up.
Vec3 magneticEastWorld(double declination) { return {std::cos(declination), -std::sin(declination), 0}; }

/// Cross-product feedback of unit vectors `measured` and `estimated`; normalised when they are > 90° apart
/// (Fusion: otherwise |a × b| shrinks towards 180° and the filter stalls upside down).
Vec3 feedback(const Vec3& measured, const Vec3& estimated) {
  Vec3 e = measured.cross(estimated);
  if (measured.dot(estimated) < 0) {
    const double n = e.norm();
    e = n > 1e-12 ? Vec3(e / n) : Vec3(estimated.unitOrthogonal());
  }
  return e;
}

/// Recovery trigger: +dt over threshold, −9·dt under, in [0, period]; true while recovery forces feedback on.
bool stepTrigger(double& trigger, bool& recovering, bool overThreshold, double dt, double period,
                 std::uint64_t& recoveries) {
  trigger = std::clamp(trigger + (overThreshold ? dt : -9.0 * dt), 0.0, period);
  if (!recovering && trigger >= period) {
    recovering = true;
    ++recoveries;
  } else if (recovering && trigger <= 0) {
    recovering = false;
  }
  return recovering;
}

std::string num(double v) { return std::to_string(v); }

}  // namespace

Status validate(const AhrsSettings& s) {
  const auto bad = [](const std::string& key, const std::string& why) {
    return makeError("AHRS settings: " + key + " " + why);
  };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  const auto nonNegative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!nonNegative(s.gain)) return bad("gain", "must be >= 0, got " + num(s.gain));
  if (!nonNegative(s.biasGain)) return bad("biasGain", "must be >= 0");
  if (!nonNegative(s.maxBias_radps)) return bad("maxBias_radps", "must be >= 0");
  if (!positive(s.gyroRange_radps)) return bad("gyroRange_radps", "must be > 0");
  if (!std::isfinite(s.declination_rad) || std::abs(s.declination_rad) > kPi) {
    return bad("declination_rad", "must be in [-π, π]");
  }
  if (!nonNegative(s.accelRejection_rad) || !nonNegative(s.magRejection_rad)) {
    return bad("accelRejection_rad/magRejection_rad", "must be >= 0");
  }
  if (!positive(s.accelMagnitudeTolerance) || !positive(s.magFieldTolerance) || !positive(s.magDipTolerance_rad)) {
    return bad("accelMagnitudeTolerance/magFieldTolerance/magDipTolerance_rad", "must be > 0");
  }
  if (!positive(s.magReferenceTimeConstant_s)) return bad("magReferenceTimeConstant_s", "must be > 0");
  if (!positive(s.recoveryTriggerPeriod_s) || !positive(s.magRecoveryTriggerPeriod_s)) {
    return bad("recoveryTriggerPeriod_s/magRecoveryTriggerPeriod_s", "must be > 0");
  }
  if (!nonNegative(s.startupPeriod_s) || !nonNegative(s.startupGain)) {
    return bad("startupPeriod_s/startupGain", "must be >= 0");
  }
  if (!positive(s.maxSampleInterval_s)) return bad("maxSampleInterval_s", "must be > 0");
  if (!nonNegative(s.restThreshold_radps) || !positive(s.restTime_s) || !nonNegative(s.restBiasTimeConstant_s) ||
      !positive(s.restTiltTolerance_rad) || !positive(s.restFieldTolerance_rad)) {
    return bad("restThreshold_radps/restTime_s/restBiasTimeConstant_s", "out of range");
  }
  return {};
}

Quat quatExp(const Vec3& w, double dt) {
  const Vec3 half = 0.5 * dt * w;
  const double a = half.norm();
  if (a < 1e-8) {
    // Taylor: cos a ≈ 1 − a²/2, sin(a)/a ≈ 1 − a²/6 (error < 1e-33).
    const double k = 1.0 - a * a / 6.0;
    return Quat(1.0 - 0.5 * a * a, half.x() * k, half.y() * k, half.z() * k);
  }
  const double k = std::sin(a) / a;
  return Quat(std::cos(a), half.x() * k, half.y() * k, half.z() * k);
}

Result<Quat> alignFromGravityAndField(const Vec3& accel, const Vec3* mag, double declination) {
  const double an = accel.norm();
  if (!(an > 1e-9) || !finite(accel)) return makeError("AHRS align: accelerometer reading is zero or not finite");
  const Vec3 up = accel / an;
  Vec3 east;
  bool fromField = false;
  if (mag != nullptr && finite(*mag)) {
    const Vec3 e = mag->cross(up);
    if (e.norm() > 1e-6 * std::max(1.0, mag->norm())) {
      east = e.normalized();
      fromField = true;
    }
  }
  if (!fromField) {
    Vec3 x(1, 0, 0);
    east = x - x.dot(up) * up;
    if (east.norm() < 1e-6) {
      x = Vec3(0, 1, 0);
      east = x - x.dot(up) * up;
    }
    east.normalize();
  }
  const Vec3 north = up.cross(east);
  Mat3 r_world_device;  // rows: world axes expressed in the device frame
  r_world_device.row(0) = east.transpose();
  r_world_device.row(1) = north.transpose();
  r_world_device.row(2) = up.transpose();
  Quat q(r_world_device);
  if (fromField) {
    // The field gives magnetic east; true = magnetic + D turns the frame about up by −D.
    q = Quat(Eigen::AngleAxisd(-declination, kUp)) * q;
  }
  q.normalize();
  return q;
}

void restart(AhrsState& state, bool keepBias) {
  const Vec3 bias = state.gyroBias_radps;
  const AhrsDiagnostics diag = state.diag;
  const Timestamp last = state.lastStamp;
  const bool hadStamp = state.hasStamp;
  state = AhrsState{};
  if (keepBias) state.gyroBias_radps = bias;
  state.diag = diag;
  state.diag.initialising = true;
  state.lastStamp = last;
  state.hasStamp = hadStamp;
}

Status update(AhrsState& st, const AhrsSettings& s, const ImuSample& sample) {
  AhrsDiagnostics& d = st.diag;
  if (!sample.hasGyro || !finite(sample.gyro_radps) || (sample.hasAccel && !finite(sample.accel_mps2)) ||
      (sample.hasMag && !finite(sample.mag_uT))) {
    ++d.invalidSamples;
    return makeError("AHRS: sample at t=" + num(sample.stamp.seconds()) + " s has no gyro or non-finite values");
  }
  const Vec3* mag = (s.useMagnetometer && sample.hasMag) ? &sample.mag_uT : nullptr;

  // ---- time ----
  if (!st.hasStamp) {
    st.hasStamp = true;
    st.lastStamp = sample.stamp;
  } else {
    const Duration interval = sample.stamp - st.lastStamp;
    if (interval <= Duration::zero()) {
      ++d.rejectedIntervals;
      return makeError("AHRS: sample interval " + std::to_string(interval.count()) +
                       " ns at t=" + num(sample.stamp.seconds()) + " s is not positive; sample refused");
    }
    const double dtGap = std::chrono::duration<double>(interval).count();
    if (dtGap > s.maxSampleInterval_s) {
      ++d.gaps;
      restart(st, true);
      st.lastStamp = sample.stamp;
      if (sample.hasAccel) {
        if (auto q = alignFromGravityAndField(sample.accel_mps2, mag, s.declination_rad)) {
          st.q_world_device = *q;
          st.aligned = true;
        }
      }
      return makeError("AHRS: gap of " + num(dtGap * 1e3) + " ms before t=" + num(sample.stamp.seconds()) +
                       " s exceeds maxSampleInterval " + num(s.maxSampleInterval_s * 1e3) + " ms; filter restarted");
    }
  }
  const double dt = [&] {
    const double v = std::chrono::duration<double>(sample.stamp - st.lastStamp).count();
    return v;
  }();
  st.lastStamp = sample.stamp;
  ++d.updates;

  // ---- first alignment ----
  if (!st.aligned) {
    if (sample.hasAccel) {
      if (auto q = alignFromGravityAndField(sample.accel_mps2, mag, s.declination_rad)) {
        st.q_world_device = *q;
        st.aligned = true;
      }
    }
    if (dt <= 0) return {};
  }

  // ---- gyro saturation: the rate is clipped, so lean on gravity and field again (restart the ramp) ----
  const Vec3& w = sample.gyro_radps;
  if (sample.gyroSaturated || w.cwiseAbs().maxCoeff() >= 0.98 * s.gyroRange_radps) {
    ++d.gyroSaturations;
    st.rampElapsed_s = 0;
    d.initialising = true;
  }

  // ---- gain ramp ----
  double gain = s.gain;
  d.initialising = st.rampElapsed_s < s.startupPeriod_s;
  if (d.initialising) {
    gain = s.startupGain + (s.gain - s.startupGain) * (st.rampElapsed_s / s.startupPeriod_s);
    st.rampElapsed_s += dt;
  }

  const Quat qInv = st.q_world_device.conjugate();
  const Vec3 gEst = qInv * kUp;  // estimated up, device frame
  Vec3 eAccel(0, 0, 0);
  Vec3 eMag(0, 0, 0);
  bool useAccel = false;
  bool useMag = false;

  // ---- accelerometer ----
  d.accelRejected = false;
  if (sample.hasAccel && sample.accel_mps2.norm() > 1e-9 && !sample.accelSaturated) {
    const double an = sample.accel_mps2.norm();
    const Vec3 a = sample.accel_mps2 / an;
    d.accelError_rad = angleBetween(a, gEst);
    const bool over = (s.accelRejection_rad > 0 && d.accelError_rad > s.accelRejection_rad) ||
                      std::abs(an / kStandardGravity_mps2 - 1.0) > s.accelMagnitudeTolerance;
    const bool recovering =
        stepTrigger(st.accelTrigger_s, d.accelRecovering, over, dt, s.recoveryTriggerPeriod_s, d.accelRecoveries);
    useAccel = d.initialising || !over || recovering;
    if (useAccel) {
      eAccel = feedback(a, gEst);
    } else {
      d.accelRejected = true;
      ++d.accelRejections;
    }
  }

  // ---- magnetometer (heading only) ----
  d.magRejected = false;
  if (mag != nullptr) {
    const Vec3 east = mag->cross(gEst);
    const double en = east.norm();
    const double mn = mag->norm();
    if (en > 1e-6 * std::max(1.0, mn)) {
      const Vec3 eastMeas = east / en;
      const Vec3 eastEst = qInv * magneticEastWorld(s.declination_rad);
      d.magError_rad = angleBetween(eastMeas, eastEst);
      const double dip = std::asin(std::clamp(-mag->dot(gEst) / mn, -1.0, 1.0));
      const bool haveRef = st.magRefNorm_uT > 0;
      const bool fieldOff = haveRef && (std::abs(mn / st.magRefNorm_uT - 1.0) > s.magFieldTolerance ||
                                        std::abs(dip - st.magRefDip_rad) > s.magDipTolerance_rad);
      const bool over = (s.magRejection_rad > 0 && d.magError_rad > s.magRejection_rad) || fieldOff;
      const bool recovering =
          stepTrigger(st.magTrigger_s, d.magRecovering, over, dt, s.magRecoveryTriggerPeriod_s, d.magRecoveries);
      useMag = d.initialising || !over || recovering;
      if (useMag) {
        eMag = feedback(eastMeas, eastEst);
        // The reference field follows accepted samples; a recovery adopts the new field outright.
        if (!haveRef || recovering) {
          st.magRefNorm_uT = mn;
          st.magRefDip_rad = dip;
        } else {
          const double k = std::min(1.0, dt / s.magReferenceTimeConstant_s);
          st.magRefNorm_uT += k * (mn - st.magRefNorm_uT);
          st.magRefDip_rad += k * (dip - st.magRefDip_rad);
        }
      } else {
        d.magRejected = true;
        ++d.magRejections;
      }
    }
  }
  const Vec3 e = eAccel + eMag;

  // ---- gyro bias: integral feedback (Mahony eq. 34) and the at-rest estimator ----
  if (!d.initialising && useAccel && s.biasGain > 0) {
    st.gyroBias_radps -= s.biasGain * e * dt;
  }
  const Vec3 corrected = w - st.gyroBias_radps;
  {
    const double k = std::min(1.0, dt / 0.2);
    const bool first = st.restAccel.squaredNorm() == 0;
    if (sample.hasAccel)
      st.restAccel = first ? sample.accel_mps2 : Vec3(st.restAccel + k * (sample.accel_mps2 - st.restAccel));
    if (mag != nullptr) {
      st.restMag = st.restMag.squaredNorm() == 0 ? *mag : Vec3(st.restMag + k * (*mag - st.restMag));
    }
    const bool still =
        corrected.norm() < s.restThreshold_radps &&
        (st.restAccelRef.squaredNorm() == 0 || angleBetween(st.restAccel, st.restAccelRef) < s.restTiltTolerance_rad) &&
        (mag == nullptr || st.restMagRef.squaredNorm() == 0 ||
         angleBetween(st.restMag, st.restMagRef) < s.restFieldTolerance_rad);
    if (still && st.restAccelRef.squaredNorm() != 0) {
      st.restElapsed_s += dt;
    } else {
      st.restElapsed_s = 0;
      st.restAccelRef = st.restAccel;
      st.restMagRef = st.restMag;
    }
  }
  d.atRest = st.restElapsed_s >= s.restTime_s;
  if (d.atRest && s.restBiasTimeConstant_s > 0 && !sample.gyroSaturated) {
    st.gyroBias_radps += std::min(1.0, dt / s.restBiasTimeConstant_s) * (w - st.gyroBias_radps);
  }
  st.gyroBias_radps = st.gyroBias_radps.cwiseMax(-s.maxBias_radps).cwiseMin(s.maxBias_radps);

  // ---- integrate: q ← q ⊗ exp(½ (ω − b̂ + k·e) dt) ----
  st.omega_radps = w - st.gyroBias_radps;
  st.q_world_device = st.q_world_device * quatExp(st.omega_radps + gain * e, dt);
  st.q_world_device.normalize();
  return {};
}

// ---- heading and errors ------------------------------------------------------------------------------------

Result<double> headingOfAxis(const Quat& q, const Vec3& axis) {
  const Vec3 f = q * axis;
  const double h = std::hypot(f.x(), f.y());
  if (h < 1e-6 * f.norm() || !(f.norm() > 0)) {
    return makeError("heading: the axis is vertical (within 1e-6 rad); heading undefined");
  }
  double az = std::atan2(f.x(), f.y());
  if (az < 0) az += 2 * kPi;
  return az;
}

Result<double> compassHeading(const Vec3& accel, const Vec3& mag, const Vec3& axis, double declination) {
  const Vec3 eastRaw = mag.cross(accel);
  if (!(accel.norm() > 0) || eastRaw.norm() < 1e-6 * accel.norm() * mag.norm() || !(mag.norm() > 0)) {
    return makeError("compass: accelerometer and magnetometer are parallel or zero; heading undefined");
  }
  const Vec3 up = accel.normalized();
  const Vec3 east = eastRaw.normalized();
  const Vec3 north = up.cross(east);
  const double x = axis.dot(east);
  const double y = axis.dot(north);
  if (std::hypot(x, y) < 1e-6 * axis.norm()) return makeError("compass: the axis is vertical; heading undefined");
  double az = std::atan2(x, y) + declination;
  az = std::fmod(az, 2 * kPi);
  if (az < 0) az += 2 * kPi;
  return az;
}

double tiltError(const Quat& estimate, const Quat& truth) {
  return angleBetween(estimate.conjugate() * kUp, truth.conjugate() * kUp);
}

double headingError(const Quat& estimate, const Quat& truth) {
  Quat e = estimate * truth.conjugate();
  if (e.w() < 0) e.coeffs() = -e.coeffs();
  double a = 2.0 * std::atan2(e.z(), e.w());
  if (a > kPi) a -= 2 * kPi;
  if (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace facelight::motion
