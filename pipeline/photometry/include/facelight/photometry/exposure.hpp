#pragma once
// Exposure: the relative linear signal s of a pixel ↔ the luminance L of the scene point it sees, through the
// frame's exposure time t, analogue gain g_a, digital gain g_d and f-number N, and the sensor's calibration C:
//
//   s = L · t · g_a · g_d / (N² · C)                                              (docs/photometry.md §1)
//
// C (cd·s/m²) is the luminance × time / N² that brings a unity-gain pixel to full scale. It comes from the board (a
// measured radiometric constant), or from the sensor's ISO speed S by one of two ISO definitions:
//   - ISO 12232:2006 saturation-based speed: S_sat = 78 / H_sat with the focal-plane exposure H = q·L·t/N² (lux·s),
//     q = 0.65 (the standard's lens factor: transmittance, vignetting, cos⁴) ⇒ C = 78/(q·S) (= 120/S);
//   - the reflected-light meter equation (ISO 2720:1974; ISO 12232 Annex): N²/t = L·S/K, K = 12.5 cd·s/m² (per ISO
//     unit): an auto-exposure that meters luminance L puts it at the signal s_m (18 % grey: 0.18) ⇒ C = K/(S·s_m).
// The per-channel form divides by the white-balance gains (red, 1, blue), as V4L2 (RED_BALANCE/BLUE_BALANCE, once
// converted from device units) and libcamera (ColourGains) report them. Units: luminance cd/m², illuminance lux,
// exposure seconds; "luminance" of a colour channel is the luminance-equivalent radiance that channel sees.
#include <array>
#include <cstdint>
#include <optional>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/photometry/response.hpp"

namespace facelight::photometry {

inline constexpr double kMeterConstantK_cdm2 = 12.5;  ///< ISO 2720 reflected-light meter constant K (cd·s/m²)
inline constexpr double kIsoLensFactorQ = 0.65;       ///< ISO 12232 q: focal-plane illuminance = q·L/N²
inline constexpr double kIsoSaturationConstant = 78;  ///< ISO 12232 S_sat = 78 / H_sat (lux·s)
inline constexpr double kMinGain = 1e-3;              ///< gains outside [kMinGain, kMaxGain] are refused
inline constexpr double kMaxGain = 1e4;

/// One frame's exposure. Every field finite and > 0 (validate()).
struct Exposure {
  double exposure_s = 0;    ///< exposure (integration) time, seconds
  double analogueGain = 1;  ///< linear (1 = unity). V4L2 GAIN is in device units: convert with the board's gain law
  double digitalGain = 1;   ///< linear
  double fNumber = 0;       ///< N (the IMX219 module: 2.0)
  [[nodiscard]] double totalGain() const { return analogueGain * digitalGain; }
  /// Names the field that is NaN, infinite, ≤ 0, or (gains) outside [kMinGain, kMaxGain].
  [[nodiscard]] Status validate() const;
};

/// An Exposure from a frame's recorded controls (FrameControls: exposure_us, analogueGain; pipeline code does not
/// include drivers/, so they are passed one by one). A missing exposure time is an error (the light cannot be
/// absolute without it); a missing gain is taken as unity only when `assumeUnityGain`.
[[nodiscard]] Result<Exposure> exposureFromControls(std::optional<std::int32_t> exposure_us,
                                                    std::optional<double> analogueGain, double digitalGain,
                                                    double fNumber, bool assumeUnityGain = false);

/// log2(N²/t) − log2(g·S/100): the exposure value at ISO 100 equivalent of this exposure with a sensor of ISO speed
/// S at unity gain (EV100; the luminance metered is L = K·2^EV100/100).
[[nodiscard]] Result<double> exposureValue100_stops(const Exposure& e, double isoSpeedAtUnityGain);

/// The sensor constant C: the luminance·time/N² (cd·s/m²) that brings a unity-gain pixel to full scale.
struct SensorCalibration {
  double saturation_cds_m2 = 0;
  [[nodiscard]] Status validate() const;  ///< finite and > 0
};
/// C from the ISO 12232 saturation-based speed at unity gain: 78/(q·S).
[[nodiscard]] Result<SensorCalibration> calibrationFromSaturationSpeed(double isoSpeed);
/// C from the reflected-light meter equation: the luminance K/S (at N²/t = 1) reads `meteredSignal` (linear, (0, 1]).
[[nodiscard]] Result<SensorCalibration> calibrationFromMeterEquation(double isoSpeed, double meteredSignal = 0.18,
                                                                     double meterK_cdm2 = kMeterConstantK_cdm2);
/// The meter equation itself: the luminance L = K·N²/(t·S·g) an exposure meters (S at unity gain).
[[nodiscard]] Result<double> meteredLuminance_cdm2(const Exposure& e, double isoSpeedAtUnityGain,
                                                   double meterK_cdm2 = kMeterConstantK_cdm2);

/// Signal per unit luminance, t·g/(N²·C) (1/(cd/m²)).
[[nodiscard]] Result<double> signalPerLuminance(const Exposure& e, const SensorCalibration& c);

/// L → s (unclipped: s > 1 is a clipped pixel). Errors: non-finite or negative L, invalid exposure or calibration.
[[nodiscard]] Result<double> signalFromLuminance(double luminance_cdm2, const Exposure& e, const SensorCalibration& c);
/// s (with its bound) → L (the bound kept). Errors: non-finite or negative s, invalid exposure or calibration.
[[nodiscard]] Result<Bounded> luminanceFromSignal_cdm2(const Bounded& signal, const Exposure& e,
                                                       const SensorCalibration& c);
/// A code all the way to luminance (linearFromCode, then luminanceFromSignal_cdm2).
[[nodiscard]] Result<Bounded> luminanceFromCode_cdm2(double code, const PixelEncoding& enc, const Exposure& e,
                                                     const SensorCalibration& c);
/// Luminance all the way to a code (clipped/black flagged).
[[nodiscard]] Result<EncodedPixel> codeFromLuminance(double luminance_cdm2, const PixelEncoding& enc, const Exposure& e,
                                                     const SensorCalibration& c);

/// White-balance gains relative to green (V4L2 RED/BLUE_BALANCE once in linear units; libcamera ColourGains).
struct WhiteBalanceGains {
  double red = 1;
  double blue = 1;
  [[nodiscard]] Vec3 asVector() const { return {red, 1.0, blue}; }
  [[nodiscard]] Status validate() const;  ///< finite, in [kMinGain, kMaxGain]
};
/// The camera's white-balanced RGB → the sensor's own (un-white-balanced) RGB: divide by the gains.
[[nodiscard]] Result<Vec3> removeWhiteBalance(const Vec3& balanced, const WhiteBalanceGains& wb);
[[nodiscard]] Result<Vec3> applyWhiteBalance(const Vec3& raw, const WhiteBalanceGains& wb);

using BoundedRgb = std::array<Bounded, 3>;
/// Per channel: codes → luminance-equivalent scene RGB (cd/m²) with each channel's bound; WB gains removed.
[[nodiscard]] Result<BoundedRgb> sceneRgbFromCodes_cdm2(const std::array<double, 3>& codes, const PixelEncoding& enc,
                                                        const Exposure& e, const SensorCalibration& c,
                                                        const WhiteBalanceGains& wb);
/// Per channel: scene RGB (cd/m²) → codes through the exposure, the WB gains and the response.
[[nodiscard]] Result<std::array<EncodedPixel, 3>> codesFromSceneRgb(const Vec3& rgb_cdm2, const PixelEncoding& enc,
                                                                    const Exposure& e, const SensorCalibration& c,
                                                                    const WhiteBalanceGains& wb);

/// log2(a/b): how many stops a is above b. NaN when either is ≤ 0 or non-finite.
[[nodiscard]] double stopsBetween(double a, double b);

}  // namespace facelight::photometry
