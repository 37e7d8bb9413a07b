#pragma once
// The median the robust fits share (MAD scales, per-subject albedo): the upper median v[n/2] of the sorted values
// (for an even count, the larger middle one), by selection (std::nth_element, linear time); 0 for none.
#include <algorithm>
#include <vector>

namespace facelight::light {

[[nodiscard]] inline double medianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace facelight::light
