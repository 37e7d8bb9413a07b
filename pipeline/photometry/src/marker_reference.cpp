#include "facelight/photometry/marker_reference.hpp"

#include <algorithm>
#include <cmath>

namespace facelight::photometry {

Status MarkerPrint::validate() const {
  if (!(std::isfinite(white) && std::isfinite(black) && std::isfinite(whiteSigma)))
    return makeError("marker print: reflectances must be finite");
  if (!(black >= 0 && black < white && white <= 1))
    return makeError("marker print: need 0 <= black < white <= 1 (white " + std::to_string(white) + ", black " +
                     std::to_string(black) + ")");
  if (whiteSigma < 0) return makeError("marker print: white sigma is negative");
  return {};
}

namespace {

double median(std::vector<double> v) {
  const std::size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  if (v.size() % 2 == 1) return v[k];
  const double hi = v[k];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k)));
}

// The 1-σ of a median of n samples from their spread: 1.2533·σ/√n, σ from the MAD (× 1.4826).
double medianSigma(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = median(v);
  std::vector<double> dev;
  dev.reserve(v.size());
  for (double x : v) dev.push_back(std::abs(x - m));
  return 1.2533 * 1.4826 * median(dev) / std::sqrt(static_cast<double>(v.size()));
}

const Vec3 kRec709{0.2126, 0.7152, 0.0722};

}  // namespace

Result<MarkerIlluminance> markerIlluminance(const std::vector<MarkerCellSample>& cells, const PixelEncoding& enc,
                                            const Exposure& e, const SensorCalibration& c, const WhiteBalanceGains& wb,
                                            const MarkerPrint& print, int minCells, double minContrast) {
  if (Status s = print.validate(); !s) return s.error();
  if (Status s = wb.validate(); !s) return s.error();
  std::array<std::vector<double>, 3> whiteCodes, blackCodes;
  std::vector<double> whiteY, blackY;  // per cell, luminance (cd/m²), for the spread
  const Vec3 g = wb.asVector();
  for (const MarkerCellSample& cell : cells) {
    auto& codes = cell.white ? whiteCodes : blackCodes;
    double y = 0;
    for (std::size_t ch = 0; ch < 3; ++ch) {
      codes[ch].push_back(cell.codes[ch]);
      auto l = luminanceFromCode_cdm2(cell.codes[ch], enc, e, c);
      if (!l) return makeError("marker cell: " + l.error().message);
      y += kRec709[static_cast<int>(ch)] * l->value / g[static_cast<int>(ch)];
    }
    (cell.white ? whiteY : blackY).push_back(y);
  }
  MarkerIlluminance out;
  out.whiteCells = static_cast<int>(whiteY.size());
  out.blackCells = static_cast<int>(blackY.size());
  if (out.whiteCells < minCells || out.blackCells < minCells)
    return makeError("marker cells: " + std::to_string(out.whiteCells) + " white and " +
                     std::to_string(out.blackCells) + " black sampled, " + std::to_string(minCells) +
                     " of each needed");
  const double dRho = print.white - print.black;
  double yWhite = 0, yBlack = 0;
  for (std::size_t ch = 0; ch < 3; ++ch) {
    std::array<double, 2> L{};
    for (int k = 0; k < 2; ++k) {
      const double code = median(k == 0 ? whiteCodes[ch] : blackCodes[ch]);
      auto l = luminanceFromCode_cdm2(code, enc, e, c);
      if (!l) return makeError("marker cells: " + l.error().message);
      if (k == 0 && l->bound == Bound::Lower)
        return makeError(std::string("marker cells: the white cells are clipped in ") + "RGB"[ch] +
                         " (the exposure only bounds the light from below)");
      L[static_cast<std::size_t>(k)] = l->value / g[static_cast<int>(ch)];
    }
    if (!(L[0] > L[1]))
      return makeError(std::string("marker cells: the black cells are not darker than the white in ") + "RGB"[ch]);
    out.illuminance_lux[static_cast<int>(ch)] = kPi * (L[0] - L[1]) / dRho;
    yWhite += kRec709[static_cast<int>(ch)] * L[0];
    yBlack += kRec709[static_cast<int>(ch)] * L[1];
  }
  out.contrast = (yWhite - yBlack) / (yWhite + yBlack);
  if (!(out.contrast >= minContrast))
    return makeError("marker cells: contrast " + std::to_string(out.contrast).substr(0, 5) + " below " +
                     std::to_string(minContrast).substr(0, 4) + " (the cells blurred into each other, or half hidden)");
  out.luminous_lux = kRec709.dot(out.illuminance_lux);
  // First order: σ_E/E from the two medians' σ (in the difference) and the white's reflectance σ (in the slope).
  const double dL = out.luminous_lux * dRho / kPi;
  const double sL = std::hypot(medianSigma(whiteY), medianSigma(blackY));
  const double rel = std::hypot(dL > 0 ? sL / dL : 0.0, print.whiteSigma / dRho);
  out.sigma_lux = out.luminous_lux * rel;
  return out;
}

}  // namespace facelight::photometry
