#pragma once
// facelight-eval yaleb --calibrate K...: what a per-user calibration (light/user_calibration.hpp) buys when K frames
// of the user come with a known light (in the field: the sun from the ephemeris and the IMU under a clear sky).
#include <string>
#include <vector>

#include "yaleb_eval.hpp"

namespace facelight::eval {

struct CalibrationRow {
  int k = 0;
  std::size_t n = 0;  ///< scored images (all draws pooled)
  Summary before, after;
  double meanCorrection_deg = 0;
};

/// For each subject and each of `draws` seeded draws, K of its estimated images (with their true lights) calibrate
/// the user; the subject's other images are corrected and scored, against the same images uncorrected. Failed
/// estimates never calibrate and count as 180° on both sides.
[[nodiscard]] std::vector<CalibrationRow> userCalibrationStudy(const ConfigResult& r, const std::vector<int>& ks,
                                                               int draws, unsigned seed);
[[nodiscard]] std::string calibrationMarkdown(const std::string& estimator, const std::vector<CalibrationRow>& rows);

}  // namespace facelight::eval
