#pragma once
// The user's face frame calibrated against the astronomical sun, as the unit is used: outdoors, a site and a clock
// known, the compass not necessarily calibrated.
//
// The shading fit reads the light in the frame of the face model, and a real user's face sits in it pitched by a few
// degrees (how the head is held, the face's shape): on yaleb-dev that per-user pitch is most of the error left
// (docs/face-model.md: rotating each subject's estimates by the best pitch would take the median from 5.6° to 4.6°),
// and neither shading nor landmarks observe it. The sun does: while it lights the face, the face's sun and the
// astronomical one (solarPosition, through the IMU's orientation) are the same light. Only the elevation is compared
// — it hangs on gravity, which the AHRS knows well, while the azimuth also carries the compass error — so the one
// unknown is the pitch φ of the user's face frame about the head's x axis (ear to ear):
//
//   φ = argmin Σᵢ wᵢ ρ(el(R_world_head,i · Rx(φ) · eᵢ) − βᵢ) + λ φ²
//
// eᵢ the face light in the head frame (as estimated, uncorrected), βᵢ the astronomical elevation, ρ Tukey's
// biweight (a lamp, a reflection or a misread frame is an outlier), λ a prior towards no correction in pair
// equivalents, solved by Gauss–Newton (d el/dφ = [R (x̂ × Rx(φ) e)]_up / cos el). A pair says nothing where the head's
// x axis is vertical (the Jacobian vanishes there), which the solve weighs by itself. The correction then applies to
// every estimate, with or without a site: corrected camera direction = R_cam_head · Rx(φ) · R_cam_headᵀ · l.
//
// Pure: no clocks, no I/O. Not thread-safe per instance.
#include <cstddef>
#include <deque>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"

namespace facelight::geo {

struct SunCalibrationSettings {
  double prior = 2.0;                 ///< λ, pairs' worth of "no correction" (unit Jacobian)
  double tukeyC_deg = 12.0;           ///< Tukey's c on the elevation residuals
  int robustRounds = 2;               ///< re-weighting rounds after the first solve
  double maxCorrection_deg = 20.0;    ///< |φ| is clamped to this (a face is not held 20° off its model)
  double minSunElevation_deg = 5.0;   ///< a lower sun is not used (refraction, terrain, light from the ground)
  double maxElevationGap_deg = 30.0;  ///< a face light farther in elevation from the sun is another light
  double minConfidence = 0.3;         ///< as SunFusionSettings::minConfidence
  double minDistinct_deg = 2.0;       ///< a pair whose head-frame sun is this close to the last kept one is a repeat
  std::size_t maxPairs = 300;         ///< the newest kept
};

class SunPitchCalibration {
 public:
  explicit SunPitchCalibration(SunCalibrationSettings s = {}) : s_(s) {}

  /// Why add() kept or refused a pair.
  enum class Outcome { Kept, Repeat, SunLow, NoLight, Diffuse, TooFar, Invalid };
  /// One frame: `headLight` the estimate's strongest light in the head frame (uncorrected), `R_world_head` the head
  /// in the world (ENU), `sunEnu` the astronomical sun (unit). Re-solves φ when the pair is kept.
  Outcome add(const Vec3& headLight, double confidence, bool overcast, const Mat3& R_world_head, const Vec3& sunEnu);

  [[nodiscard]] std::size_t count() const { return pairs_.size(); }
  [[nodiscard]] double pitch() const { return pitch_; }  ///< φ, radians (0 without pairs)
  [[nodiscard]] Mat3 rotation() const;                   ///< Rx(φ), head frame
  /// The estimate (camera frame) with every light and the ambient SH turned by R_cam_head · Rx(φ) · R_cam_headᵀ.
  [[nodiscard]] LightEstimate corrected(const LightEstimate& camera, const Quat& R_cam_head) const;
  void clear();

 private:
  struct Pair {
    Vec3 e;     // head frame, unit
    Mat3 R;     // world from head
    double el;  // β, radians
    double w;
    Vec3 sunHead;  // R⁻¹ sun: for the repeat test
  };
  void solve();
  SunCalibrationSettings s_;
  std::deque<Pair> pairs_;
  double pitch_ = 0;
};

[[nodiscard]] const char* sunCalibrationOutcomeName(SunPitchCalibration::Outcome o);

}  // namespace facelight::geo
