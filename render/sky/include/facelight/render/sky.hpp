#pragma once
// Daylight sky for lighting virtual objects: Preetham, Shirley & Smits 1999 ("A Practical Analytic Model for
// Daylight", SIGGRAPH; Appendix 2) for clear skies, the CIE standard overcast sky (Moon & Spencer 1942; CIE S 011)
// for overcast, and defined, tested behaviour at every edge of those models (render/sky/README.md):
//
//   turbidity T   accepted in [kMinTurbidity, kMaxTurbidity] = [1.5, 10]; outside it is clamped and flagged.
//                 Below 1.2029 B_Y > 0 and the Perez function grows towards the horizon (2.9e18 at T = 1);
//                 below 1.2288 the zenith luminance is negative with the sun high; above 11.23 it is negative with
//                 the sun on the horizon (numerics.md §3.1). The fit range [2, 6] is flagged "extrapolated".
//   view zenith   θ >= 90° (at/below the horizon) sees the ground: a Lambertian plane of albedo groundAlbedo lit
//                 by this sky and the sun, L = ρ/π (E_sky + E_sun cos θs), so no e^{B/cos θ} is ever evaluated
//                 there. cos θ is clamped to >= 1e-6 above the horizon (B < 0 for every accepted T: no overflow).
//   sun zenith    θs in [0°, 90°]: the model. Sun below the horizon, elevation e in [−6°, 0) (civil twilight): the
//                 model at θs = 90° scaled by smoothstep((e + 6°)/6°) — a continuous fallback, not a twilight
//                 model; no sun disk. e < −6°: night, a uniform floor of kNightLuminance. The floor is added in
//                 every state (negligible by day), so luminance is continuous across the states.
//   overcast      CIE overcast L(θ) = L_z (1 + 2 cos θ)/3 with L_z = 0.123 + 8.6 sin(e) kcd/m² (Krochmann &
//                 Seidl 1974), neutral (D65) colour, no sun disk (the sun is behind cloud), same twilight/night.
//
// Units: luminance in kcd/m² (the paper's Y_z unit); RGB is linear Rec.709/sRGB primaries, D65 white, scaled so
// that 0.2126 R + 0.7152 G + 0.0722 B is the luminance. Sun illuminance in klux (kcd/m² · sr).
// Directions are ENU (x east, y north, z up), unit, pointing towards the sky / the sun.
#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::sky {

inline constexpr double kMinTurbidity = 1.5;
inline constexpr double kMaxTurbidity = 10.0;
inline constexpr double kFitMinTurbidity = 2.0;  ///< Preetham's fit range
inline constexpr double kFitMaxTurbidity = 6.0;
inline constexpr double kTwilightElevation = -6.0 * kPi / 180.0;  ///< civil twilight ends here
inline constexpr double kNightLuminance = 1e-6;                   ///< kcd/m² (1 mcd/m²): the night floor
inline constexpr double kSunAngularRadius = 0.26667 * kPi / 180.0;
inline constexpr double kExtraterrestrialIlluminance = 128.0;  ///< klux, sun at the top of the atmosphere

enum class SkyCondition { Clear, Overcast };
enum class SunState { Day, Twilight, Night };

struct SkyParams {
  Vec3 sunDirection{0, 0, 1};  ///< ENU, towards the sun; normalised by create(); must be finite and non-zero
  double turbidity = 3.0;      ///< Preetham T (clear skies only)
  SkyCondition condition = SkyCondition::Clear;
  double groundAlbedo = 0.2;  ///< [0, 1], the ground seen below the horizon
};

struct SkyDiagnostics {
  double turbidityUsed = 0;
  bool turbidityClamped = false;       ///< the requested T was outside [kMinTurbidity, kMaxTurbidity]
  bool turbidityExtrapolated = false;  ///< T used is outside the fit range [2, 6]
  SunState sunState = SunState::Day;
  double sunElevation = 0;  ///< radians
  double twilightFactor = 1;
};

// ---- Preetham building blocks (exposed for tests) -------------------------------------------------------------
struct PerezCoefficients {
  double a = 0, b = 0, c = 0, d = 0, e = 0;
};
/// Paper coefficients (Preetham Appendix 2, the 4-digit set): luminance Y and chromaticities x, y.
[[nodiscard]] PerezCoefficients perezLuminance(double turbidity);
[[nodiscard]] PerezCoefficients perezX(double turbidity);
[[nodiscard]] PerezCoefficients perezY(double turbidity);
/// F(θ, γ) = (1 + A e^{B / cos θ})(1 + C e^{D γ} + E cos² γ).
[[nodiscard]] double perez(const PerezCoefficients& p, double cosTheta, double gamma);
/// Zenith (Y kcd/m², x, y) for turbidity T and sun zenith θs (radians, used as given: callers clamp).
struct XyY {
  double x = 0, y = 0, luminance = 0;
};
[[nodiscard]] XyY zenith(double turbidity, double sunZenith);
/// CIE xyY → linear Rec.709 RGB (D65). y <= 1e-9 gives black; negative (out-of-gamut) channels clamp to 0.
[[nodiscard]] Vec3 xyYToLinearRgb(const XyY& c);
[[nodiscard]] double luminanceOf(const Vec3& rgb);  ///< 0.2126 R + 0.7152 G + 0.0722 B

class Sky {
 public:
  /// Errors: non-finite or zero sun direction, non-finite turbidity, albedo outside [0, 1].
  [[nodiscard]] static Result<Sky> create(const SkyParams& params);

  /// Sky radiance towards `dir` (sun disk excluded), linear RGB kcd/m². Below the horizon: the ground.
  [[nodiscard]] Vec3 radiance(const Vec3& dir) const;
  /// Preetham/CIE luminance and chromaticity towards an upper-hemisphere `dir` before twilight scaling and floor.
  [[nodiscard]] XyY modelXyY(const Vec3& dir) const;

  /// The sun as a directional light (kept out of the SH): illuminance on a plane facing the sun, RGB klux.
  /// Zero when the sun is below the horizon or the sky is overcast.
  [[nodiscard]] Vec3 sunIlluminance() const { return sunIlluminance_; }
  [[nodiscard]] bool sunVisible() const { return sunIlluminance_.maxCoeff() > 0; }
  [[nodiscard]] const Vec3& sunDirection() const { return sun_; }
  [[nodiscard]] double sunSolidAngle() const;
  /// Horizontal illuminance from the sky alone (upper hemisphere, cosine-weighted), RGB klux.
  [[nodiscard]] const Vec3& skyHorizontalIlluminance() const { return skyHorizontal_; }
  [[nodiscard]] const Vec3& groundRadiance() const { return ground_; }
  [[nodiscard]] const SkyDiagnostics& diagnostics() const { return diag_; }
  [[nodiscard]] const SkyParams& params() const { return params_; }

 private:
  [[nodiscard]] Vec3 upperRadiance(const Vec3& dir) const;
  SkyParams params_;
  SkyDiagnostics diag_;
  Vec3 sun_{0, 0, 1};
  double sunZenithModel_ = 0;  // θs clamped to [0, π/2]
  PerezCoefficients pY_, px_, py_;
  XyY zenith_;
  double normY_ = 1, normx_ = 1, normy_ = 1;  // F(0, θs) per quantity
  Vec3 sunIlluminance_ = Vec3::Zero();
  Vec3 skyHorizontal_ = Vec3::Zero();
  Vec3 ground_ = Vec3::Zero();
};

/// Transmittance-based sun colour (Preetham Appendix 2 attenuation terms, simplified to three wavelengths):
/// E = E0 exp(−m(τ_R + τ_a)) per channel, Rayleigh τ_R = 0.008735 λ^−4.08 (Leckner 1978), aerosol Ångström
/// τ_a = β λ^−1.3 with β = 0.04608 T − 0.04586 (Preetham), air mass m by Kasten & Young 1989; λ = 0.61, 0.55,
/// 0.465 µm for R, G, B. Ozone and water vapour absorption are omitted (a few percent in the visible).
[[nodiscard]] Vec3 sunIlluminanceClear(double turbidity, double sunZenith);
/// Kasten & Young 1989 relative optical air mass (zenith in radians, <= 90°).
[[nodiscard]] double airMass(double sunZenith);

}  // namespace facelight::sky
