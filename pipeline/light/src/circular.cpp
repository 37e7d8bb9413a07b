#include "facelight/light/circular.hpp"

#include <cmath>
#include <limits>

namespace facelight::light {

double wrapAngle(double a) {
  constexpr double twoPi = 2.0 * 3.14159265358979323846;
  double r = std::remainder(a, twoPi);  // in [−π, π]
  if (r <= -3.14159265358979323846) r += twoPi;
  return r;
}

CircularSummary circularSummary(std::span<const double> angles, std::span<const double> weights) {
  CircularSummary s;
  double c = 0, sn = 0, wsum = 0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(angles[i]) || !std::isfinite(w) || w <= 0) continue;
    c += w * std::cos(angles[i]);
    sn += w * std::sin(angles[i]);
    wsum += w;
    ++s.n;
  }
  if (s.n == 0 || wsum <= 0) {
    s.mean = std::numeric_limits<double>::quiet_NaN();
    s.circularStd = std::numeric_limits<double>::infinity();
    return s;
  }
  c /= wsum;
  sn /= wsum;
  s.resultant = std::min(1.0, std::hypot(c, sn));
  s.meanDefined = s.resultant > kUndefinedResultant;
  s.mean = s.meanDefined ? std::atan2(sn, c) : std::numeric_limits<double>::quiet_NaN();
  // R̄ within rounding of 1 (identical angles) is a zero spread, not √(−2 ln(1 − ε)) ≈ 1.5e-8.
  const double r = s.resultant > 1.0 - 8 * std::numeric_limits<double>::epsilon() ? 1.0 : s.resultant;
  s.circularStd = s.meanDefined ? std::sqrt(-2.0 * std::log(r)) : std::numeric_limits<double>::infinity();
  return s;
}

}  // namespace facelight::light
