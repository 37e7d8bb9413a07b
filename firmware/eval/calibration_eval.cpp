#include "calibration_eval.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>

#include "facelight/light/user_calibration.hpp"

namespace facelight::eval {

std::vector<CalibrationRow> userCalibrationStudy(const ConfigResult& r, const std::vector<int>& ks, int draws,
                                                 unsigned seed) {
  std::map<std::string, std::vector<const ImageResult*>> bySubject;
  for (const auto& i : r.images) bySubject[i.subject].push_back(&i);
  std::vector<CalibrationRow> rows;
  std::mt19937 rng(seed);
  for (int k : ks) {
    CalibrationRow row;
    row.k = k;
    std::vector<ImageResult> before, after;
    double correction = 0;
    int calibrations = 0;
    for (const auto& [subject, images] : bySubject) {
      std::vector<std::size_t> usable;
      for (std::size_t i = 0; i < images.size(); ++i)
        if (!images[i]->failed) usable.push_back(i);
      if (usable.size() <= static_cast<std::size_t>(k)) continue;
      for (int d = 0; d < draws; ++d) {
        std::shuffle(usable.begin(), usable.end(), rng);
        std::vector<bool> inCal(images.size(), false);
        light::UserCalibration cal;
        for (int c = 0; c < k; ++c) {
          const ImageResult& im = *images[usable[static_cast<std::size_t>(c)]];
          cal.add(im.estimate, im.truth);  // crop frames: head frame = camera frame
          inCal[usable[static_cast<std::size_t>(c)]] = true;
        }
        const Mat3 c = cal.rotation();
        correction += cal.angle_deg();
        ++calibrations;
        for (std::size_t i = 0; i < images.size(); ++i) {
          if (inCal[i]) continue;
          ImageResult b = *images[i], a = *images[i];
          if (!a.failed) {
            a.estimate = (c * a.estimate).normalized();
            a.error_deg = radToDeg(angleBetween(a.estimate, a.truth));
          }
          before.push_back(std::move(b));
          after.push_back(std::move(a));
        }
      }
    }
    row.n = before.size();
    row.before = summarise(before);
    row.after = summarise(after);
    row.meanCorrection_deg = calibrations ? correction / calibrations : 0;
    rows.push_back(row);
  }
  return rows;
}

std::string calibrationMarkdown(const std::string& estimator, const std::vector<CalibrationRow>& rows) {
  std::string md = "### Per-user calibration with K known lights (" + estimator +
                   ")\n\nK of each subject's frames with their true light calibrate the user (Wahba rotation, "
                   "light/user_calibration.hpp); the subject's other frames are scored before and after the "
                   "correction (draws pooled).\n\n| K | n | before median / p90 | after median / p90 | mean "
                   "correction |\n|---|---|---|---|---|\n";
  char buf[256];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "| %d | %zu | %.2f / %.2f | %.2f / %.2f | %.1f° |\n", r.k, r.n, r.before.median,
                  r.before.p90, r.after.median, r.after.p90, r.meanCorrection_deg);
    md += buf;
  }
  return md;
}

}  // namespace facelight::eval
