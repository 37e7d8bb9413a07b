#pragma once
// Colour: CIE XYZ ↔ linear sRGB (IEC 61966-2-1, D65), chromaticity, correlated colour temperature by McCamy's cubic
// (McCamy 1992, "Correlated color temperature as an explicit function of chromaticity coordinates", Color Res. Appl.
// 17(2):142–144; valid ≈ 2000–12500 K near the Planckian locus), the Planckian locus (Kim et al. 2002 cubic splines,
// 1667–25000 K) and the CIE daylight locus (CIE 15:2004 §3.1, 4000–25000 K), CIELAB (CIE 15:2004 §8.2.1) and the
// CIEDE2000 colour difference (CIE 142:2001; the implementation notes of Sharma, Wu & Dalal 2005, Color Res. Appl.
// 30(1):21–30, whose 34 test pairs are the oracle). docs/photometry.md §3, §6.
#include <cstdint>
#include <string>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/photometry/exposure.hpp"

namespace facelight::photometry {

inline constexpr double kMcCamyMin_K = 2000;  ///< McCamy's cubic is within a few K of the true CCT inside this range
inline constexpr double kMcCamyMax_K = 12500;
/// Hernández-Andrés, Lee & Romero 1999 ("Calculating correlated color temperatures across the entire gamut of
/// daylight and skylight chromaticities", Appl. Opt. 38(27):5703): their 3000–50000 K fit (the first of two).
inline constexpr double kHernandezAndresMin_K = 3000;
inline constexpr double kHernandezAndresMax_K = 50000;
/// Auto: McCamy up to this, Hernández-Andrés above (McCamy is −1.3 % at 10000 K and −3.6 % at 12500 K).
inline constexpr double kCctAutoSwitch_K = 8000;
/// |Duv| beyond this (CIE 1960 uv) and the colour is too far from the Planckian locus for a CCT to mean anything
/// (CIE 15:2004 §9.5 defines CCT only near the locus; 0.05 is the bound its notes and Ohno 2014 use).
inline constexpr double kMaxCctDuv = 0.05;

struct Chromaticity {
  double x = 0, y = 0;
};

/// The D65 white (X, Y, Z) with Y = 1: x = 0.3127, y = 0.3290 (IEC 61966-2-1's white).
[[nodiscard]] Vec3 d65WhiteXyz();
/// IEC 61966-2-1 matrices (linear sRGB/Rec. 709 primaries, D65): XYZ = M·rgb, rgb = M⁻¹·XYZ.
[[nodiscard]] Mat3 linearSrgbToXyzMatrix();
[[nodiscard]] Vec3 linearSrgbToXyz(const Vec3& rgb);
[[nodiscard]] Vec3 xyzToLinearSrgb(const Vec3& xyz);
/// x = X/(X+Y+Z), y = Y/(X+Y+Z). Errors: non-finite, or X+Y+Z ≤ 0 (black has no chromaticity).
[[nodiscard]] Result<Chromaticity> chromaticityOf(const Vec3& xyz);
/// (X, Y, Z) of chromaticity (x, y) at luminance Y. Errors: y ≤ 0, non-finite.
[[nodiscard]] Result<Vec3> xyzOf(const Chromaticity& c, double Y = 1);
/// CIE 1960 UCS (u, v) = (4x, 6y)/(−2x + 12y + 3).
[[nodiscard]] Vec2 uv1960(const Chromaticity& c);

struct Cct {
  double cct_K = 0;
  double duv = 0;        ///< signed distance from the Planckian locus in CIE 1960 uv (+ above, towards green)
  bool inRange = false;  ///< within [kMcCamyMin_K, kMcCamyMax_K] and |duv| ≤ kMaxCctDuv
  std::string note;      ///< why not, when !inRange
};
/// McCamy 1992: n = (x − 0.3320)/(0.1858 − y), CCT = 449 n³ + 3525 n² + 6823.3 n + 5520.33. Out of range is said
/// (inRange, note), not refused; errors only for non-finite input or y at McCamy's epicentre (y = 0.1858).
[[nodiscard]] Result<Cct> cctMcCamy_K(const Chromaticity& c);
/// Hernández-Andrés et al. 1999: n = (x − 0.3366)/(y − 0.1735), CCT = A0 + Σ_k A_k exp(−n/t_k) (their Table 1,
/// 3000–50000 K); skies of 10000–25000 K within 0.2 % of the locus's T. Out of range said as for McCamy.
[[nodiscard]] Result<Cct> cctHernandezAndres_K(const Chromaticity& c);
enum class CctMethod : std::uint8_t { McCamy, HernandezAndres, Auto };
/// Auto: McCamy, and Hernández-Andrés when McCamy says above kCctAutoSwitch_K.
[[nodiscard]] Result<Cct> cct_K(const Chromaticity& c, CctMethod method = CctMethod::Auto);
/// CCT of a linear camera RGB: the white-balanced RGB → un-white-balanced (÷ the frame's WB gains) → XYZ by
/// `cameraToXyz` (default: the camera's colour matrix is taken to map to linear sRGB, so the sRGB matrix) → cct_K.
/// Errors: non-finite or negative RGB, all zero, bad gains.
[[nodiscard]] Result<Cct> cctOfCameraRgb_K(const Vec3& balancedRgb, const WhiteBalanceGains& wb,
                                           const Mat3& cameraToXyz = linearSrgbToXyzMatrix(),
                                           CctMethod method = CctMethod::Auto);

/// The Planckian (blackbody) locus by Kim et al. 2002 (J. Korean Phys. Soc. 41, cubic splines in 1/T and x; within
/// ~5e-4 of the integrated locus). Errors: T outside [1667, 25000] K or non-finite.
[[nodiscard]] Result<Chromaticity> planckianChromaticity(double cct_K);
/// The CIE daylight locus (CIE 15:2004 eq. 3.3–3.4): x_D by 1/T polynomials (4000–7000 K, 7000–25000 K), y_D =
/// −3.000 x² + 2.870 x − 0.275. Errors: T outside [4000, 25000] K or non-finite. D65 is at 6504 K.
[[nodiscard]] Result<Chromaticity> daylightChromaticity(double cct_K);
/// Linear sRGB of a blackbody / CIE daylight at T with luminance Y = 1 (0.2126 R + 0.7152 G + 0.0722 B = 1); may
/// have a negative channel outside the sRGB gamut (a 1667 K blackbody's blue is not), which is kept.
[[nodiscard]] Result<Vec3> blackbodyLinearSrgb(double cct_K);
[[nodiscard]] Result<Vec3> daylightLinearSrgb(double cct_K);
/// Duv of a chromaticity against the Kim locus (the nearest locus point in uv over 1667–25000 K).
[[nodiscard]] Result<double> planckianDuv(const Chromaticity& c);
/// The WB gains (red, blue relative to green) that turn a blackbody (T < 4000 K) or CIE daylight (T ≥ 4000 K) at T
/// into grey in linear sRGB: for a frame that records only a white-balance temperature (V4L2, libcamera
/// ColourTemperature). An approximation of what the ISP did (its own sensor model is not known here).
[[nodiscard]] Result<WhiteBalanceGains> whiteBalanceGainsForCct(double cct_K);

// ---- CIELAB and CIEDE2000 -------------------------------------------------------------------------------------
/// CIE 15:2004 CIELAB of XYZ relative to `white` (both with the same Y scale), with the exact ε = 216/24389, κ =
/// 24389/27 knee. Lab = (L*, a*, b*).
[[nodiscard]] Vec3 xyzToLab(const Vec3& xyz, const Vec3& white = d65WhiteXyz());
[[nodiscard]] Vec3 labToXyz(const Vec3& lab, const Vec3& white = d65WhiteXyz());
/// Encoded sRGB in [0, 1] (IEC 61966-2-1 transfer) → CIELAB (D65 white, Y_white = 1).
[[nodiscard]] Vec3 srgbToLab(const Vec3& srgbEncoded);
/// CIELAB (D65) → encoded sRGB (not clamped: out-of-gamut colours leave [0, 1]; the transfer is odd-extended).
[[nodiscard]] Vec3 labToSrgb(const Vec3& lab);
/// CIEDE2000 ΔE00 with the parametric factors kL = kC = kH = 1 by default (Sharma, Wu & Dalal 2005 eqs. 1–17,
/// including their mean-hue and hue-difference rules for C′ = 0 and |Δh′| > 180°). Symmetric in its arguments.
[[nodiscard]] double deltaE2000(const Vec3& lab1, const Vec3& lab2, double kL = 1, double kC = 1, double kH = 1);

}  // namespace facelight::photometry
