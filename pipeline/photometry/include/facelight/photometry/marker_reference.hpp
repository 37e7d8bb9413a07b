#pragma once
// The marker as a reflectance reference (issue 28): its printed white and black cells, seen by the back camera under
// the sun and sky that light the ground, measure the illuminance on the ground in every frame that sees them.
//
// A Lambertian print of reflectance ρ under the horizontal illuminance E has the luminance ρ·E/π. With each cell's
// scene luminance L (codes → linear signal → luminance through the frame's exposure: exposure.hpp), the white and
// black cells give, per colour channel c,
//
//   E_c = π · (L̃_white,c − L̃_black,c) / (ρ_white − ρ_black)                                    (docs/photometry.md §9)
//
// L̃ the median over the cells of each kind. The difference cancels what adds to every cell alike (lens flare,
// veiling glare, a black-level error); the median keeps a few cells mixed by blur or a JPEG ringing edge out. The
// measurement is in the camera's own units: a calibration constant C that is off by a factor scales E by it, and the
// find drawn through the same C (the back path) comes out right regardless — the marker calibrates the drawing, not
// the sensor. A white cell at full scale only bounds E from below: clipped, it is refused (the result says which).
//
// Uncertainty: the cells' spread (the median's 1-σ ≈ 1.2533·σ/√n of the cells' values, both kinds) and the print's
// reflectances (±0.02 on white, the usual spread of matte office paper; docs/photometry.md §9).
#include <array>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/photometry/exposure.hpp"
#include "facelight/photometry/response.hpp"

namespace facelight::photometry {

/// The print's diffuse reflectances (luminous, 0..1); the simulator's tags print at 0.85 and 0.04.
struct MarkerPrint {
  double white = 0.85;
  double black = 0.04;
  double whiteSigma = 0.02;               ///< 1-σ of the white's reflectance (the print's, unless measured)
  [[nodiscard]] Status validate() const;  ///< 0 ≤ black < white ≤ 1, sigma ≥ 0, all finite
};

/// One sampled cell: its mean codes (R, G, B; a grey camera repeats one value), white or black as printed.
struct MarkerCellSample {
  std::array<double, 3> codes{};
  bool white = false;
};

struct MarkerIlluminance {
  Vec3 illuminance_lux{0, 0, 0};  ///< E per channel (R, G, B), lux on the marker's plane
  double luminous_lux = 0;        ///< Rec. 709 luminance of the three (the channels are luminance-equivalent)
  double sigma_lux = 0;           ///< 1-σ of luminous_lux (cells' spread and the print's)
  int whiteCells = 0, blackCells = 0;
  double contrast = 0;  ///< (L̃w − L̃b)/(L̃w + L̃b) in luminance: the print's own 0.91 at 0.85 / 0.04, less with blur
};

/// E from the cells. Errors (each names what): fewer than `minCells` of either kind, a clipped white cell median (the
/// exposure bounds E from below only), a black median not below the white, a contrast below `minContrast` (motion
/// blur or a pose error mixing the cells: the print's own is 0.91; cells that took 12 % of their neighbours' print
/// have 0.7 and read E 24 % low, mixed 3:1 0.46 and half; veiling glare of 5 % of the white lowers it to 0.82 only),
/// an invalid encoding, exposure, calibration, print or WB gains. Pure.
[[nodiscard]] Result<MarkerIlluminance> markerIlluminance(const std::vector<MarkerCellSample>& cells,
                                                          const PixelEncoding& enc, const Exposure& e,
                                                          const SensorCalibration& c, const WhiteBalanceGains& wb,
                                                          const MarkerPrint& print = {}, int minCells = 3,
                                                          double minContrast = 0.7);

}  // namespace facelight::photometry
