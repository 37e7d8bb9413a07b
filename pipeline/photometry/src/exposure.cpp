#include "facelight/photometry/exposure.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace facelight::photometry {
namespace {

std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

Status positive(const char* what, double v) {
  if (!std::isfinite(v) || v <= 0) return makeError(std::string(what) + " = " + num(v) + " must be finite and > 0");
  return {};
}

Status gainOk(const char* what, double v) {
  if (!std::isfinite(v) || v < kMinGain || v > kMaxGain)
    return makeError(std::string(what) + " = " + num(v) + " is not in [" + num(kMinGain) + ", " + num(kMaxGain) + "]");
  return {};
}

Status speedOk(double s) {
  if (!std::isfinite(s) || s <= 0) return makeError("ISO speed = " + num(s) + " must be finite and > 0");
  return {};
}

}  // namespace

Status Exposure::validate() const {
  if (auto s = positive("exposure time (s)", exposure_s); !s) return s;
  if (auto s = gainOk("analogue gain", analogueGain); !s) return s;
  if (auto s = gainOk("digital gain", digitalGain); !s) return s;
  if (auto s = positive("f-number", fNumber); !s) return s;
  return {};
}

Result<Exposure> exposureFromControls(std::optional<std::int32_t> exposure_us, std::optional<double> analogueGain,
                                      double digitalGain, double fNumber, bool assumeUnityGain) {
  if (!exposure_us) return makeError("the frame recorded no exposure time: absolute light needs it");
  if (!analogueGain && !assumeUnityGain) return makeError("the frame recorded no analogue gain");
  Exposure e;
  e.exposure_s = static_cast<double>(*exposure_us) * 1e-6;
  e.analogueGain = analogueGain.value_or(1.0);
  e.digitalGain = digitalGain;
  e.fNumber = fNumber;
  if (auto s = e.validate(); !s) return s.error();
  return e;
}

Result<double> exposureValue100_stops(const Exposure& e, double iso) {
  if (auto s = e.validate(); !s) return s.error();
  if (auto s = speedOk(iso); !s) return s.error();
  return std::log2(e.fNumber * e.fNumber / e.exposure_s) - std::log2(e.totalGain() * iso / 100.0);
}

Status SensorCalibration::validate() const {
  return positive("sensor saturation constant C (cd·s/m²)", saturation_cds_m2);
}

Result<SensorCalibration> calibrationFromSaturationSpeed(double iso) {
  if (auto s = speedOk(iso); !s) return s.error();
  return SensorCalibration{kIsoSaturationConstant / (kIsoLensFactorQ * iso)};
}

Result<SensorCalibration> calibrationFromMeterEquation(double iso, double meteredSignal, double k) {
  if (auto s = speedOk(iso); !s) return s.error();
  if (!std::isfinite(meteredSignal) || meteredSignal <= 0 || meteredSignal > 1)
    return makeError("metered signal = " + num(meteredSignal) + " is not in (0, 1]");
  if (auto s = positive("meter constant K (cd·s/m²)", k); !s) return s.error();
  return SensorCalibration{k / (iso * meteredSignal)};
}

Result<double> meteredLuminance_cdm2(const Exposure& e, double iso, double k) {
  if (auto s = e.validate(); !s) return s.error();
  if (auto s = speedOk(iso); !s) return s.error();
  if (auto s = positive("meter constant K (cd·s/m²)", k); !s) return s.error();
  return k * e.fNumber * e.fNumber / (e.exposure_s * iso * e.totalGain());
}

Result<double> signalPerLuminance(const Exposure& e, const SensorCalibration& c) {
  if (auto s = e.validate(); !s) return s.error();
  if (auto s = c.validate(); !s) return s.error();
  const double k = e.exposure_s * e.totalGain() / (e.fNumber * e.fNumber * c.saturation_cds_m2);
  if (!std::isfinite(k) || k <= 0)
    return makeError("exposure × gain / (N²·C) = " + num(k) + " overflows or underflows a double");
  return k;
}

Result<double> signalFromLuminance(double l, const Exposure& e, const SensorCalibration& c) {
  if (!std::isfinite(l) || l < 0) return makeError("luminance = " + num(l) + " cd/m² must be finite and ≥ 0");
  auto k = signalPerLuminance(e, c);
  if (!k) return k.error();
  const double s = l * *k;
  if (!std::isfinite(s)) return makeError("luminance × exposure overflows a double");
  return s;
}

Result<Bounded> luminanceFromSignal_cdm2(const Bounded& signal, const Exposure& e, const SensorCalibration& c) {
  if (!std::isfinite(signal.value) || signal.value < 0)
    return makeError("linear signal = " + num(signal.value) + " must be finite and ≥ 0");
  auto k = signalPerLuminance(e, c);
  if (!k) return k.error();
  const double l = signal.value / *k;
  if (!std::isfinite(l)) return makeError("signal / exposure overflows a double (exposure too small)");
  return Bounded{l, signal.bound};
}

Result<Bounded> luminanceFromCode_cdm2(double code, const PixelEncoding& enc, const Exposure& e,
                                       const SensorCalibration& c) {
  auto s = linearFromCode(code, enc);
  if (!s) return s.error();
  return luminanceFromSignal_cdm2(*s, e, c);
}

Result<EncodedPixel> codeFromLuminance(double l, const PixelEncoding& enc, const Exposure& e,
                                       const SensorCalibration& c) {
  auto s = signalFromLuminance(l, e, c);
  if (!s) return s.error();
  return codeFromLinear(*s, enc);
}

Status WhiteBalanceGains::validate() const {
  if (auto s = gainOk("white-balance red gain", red); !s) return s;
  if (auto s = gainOk("white-balance blue gain", blue); !s) return s;
  return {};
}

Result<Vec3> removeWhiteBalance(const Vec3& balanced, const WhiteBalanceGains& wb) {
  if (auto s = wb.validate(); !s) return s.error();
  if (!balanced.allFinite()) return makeError("RGB is not finite");
  return Vec3(balanced.x() / wb.red, balanced.y(), balanced.z() / wb.blue);
}

Result<Vec3> applyWhiteBalance(const Vec3& raw, const WhiteBalanceGains& wb) {
  if (auto s = wb.validate(); !s) return s.error();
  if (!raw.allFinite()) return makeError("RGB is not finite");
  return Vec3(raw.x() * wb.red, raw.y(), raw.z() * wb.blue);
}

Result<BoundedRgb> sceneRgbFromCodes_cdm2(const std::array<double, 3>& codes, const PixelEncoding& enc,
                                          const Exposure& e, const SensorCalibration& c, const WhiteBalanceGains& wb) {
  if (auto s = wb.validate(); !s) return s.error();
  const Vec3 g = wb.asVector();
  BoundedRgb out;
  for (int ch = 0; ch < 3; ++ch) {
    auto l = luminanceFromCode_cdm2(codes[static_cast<std::size_t>(ch)], enc, e, c);
    if (!l) return makeError(std::string("channel ") + "RGB"[ch] + ": " + l.error().message);
    out[static_cast<std::size_t>(ch)] = Bounded{l->value / g[ch], l->bound};
  }
  return out;
}

Result<std::array<EncodedPixel, 3>> codesFromSceneRgb(const Vec3& rgb, const PixelEncoding& enc, const Exposure& e,
                                                      const SensorCalibration& c, const WhiteBalanceGains& wb) {
  if (auto s = wb.validate(); !s) return s.error();
  const Vec3 g = wb.asVector();
  std::array<EncodedPixel, 3> out;
  for (int ch = 0; ch < 3; ++ch) {
    auto p = codeFromLuminance(rgb[ch] * g[ch], enc, e, c);
    if (!p) return makeError(std::string("channel ") + "RGB"[ch] + ": " + p.error().message);
    out[static_cast<std::size_t>(ch)] = *p;
  }
  return out;
}

double stopsBetween(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b) || a <= 0 || b <= 0) return std::numeric_limits<double>::quiet_NaN();
  return std::log2(a / b);
}

}  // namespace facelight::photometry
