// Photometry (pipeline/photometry) at its extremes: every response at codes 0, 1, full − 1 and full scale (bounds,
// round trips), the sRGB and CIELAB knees, exposures from 1 ns to 3 h and gains at their limits (and past them:
// refused, as are NaN and zero), products that overflow a double, a zero albedo, CCTs of pure primaries and of
// colours off the locus, ΔE2000's hue wrap-around and neutral pairs (Sharma, Wu & Dalal 2005), the air mass at the
// horizon, the shadow ratio's edges. Double only (no float path).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "facelight/photometry/colour.hpp"
#include "facelight/photometry/daylight.hpp"
#include "facelight/photometry/exposure.hpp"
#include "facelight/photometry/face_light.hpp"
#include "facelight/photometry/response.hpp"
#include "table.hpp"

namespace facelight::photometry {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <class T>
std::string outcome(const Result<T>& r) {
  return r.ok() ? std::string("accepted") : "refused: " + r.error().message;
}

TEST(StabilityPhotometry, ResponsesAtEveryCodeAndTheirBounds) {
  std::vector<double> square;
  for (int i = 0; i <= 1023; ++i) square.push_back(std::pow(i / 1023.0, 2.0));
  const CameraResponse responses[] = {CameraResponse::srgb(), CameraResponse::linear(), *CameraResponse::gamma(2.2),
                                      *CameraResponse::table(square)};
  for (const auto& r : responses) {
    for (int bits : {8, 10}) {
      const PixelEncoding enc{bits, r, 0};
      const double full = enc.fullScale_codes();
      double worst = 0;
      bool boundsOk = true;
      for (int z = 0; z <= static_cast<int>(full); ++z) {
        auto s = linearFromCode(z, enc);
        if (!s) {
          boundsOk = false;
          continue;
        }
        const Bound want = z == 0 ? Bound::Upper : (z == static_cast<int>(full) ? Bound::Lower : Bound::Exact);
        boundsOk = boundsOk && s->bound == want && std::isfinite(s->value);
        if (s->bound == Bound::Exact) worst = std::max(worst, std::abs(codeFromLinear(s->value, enc)->code - z));
      }
      record({"photometry/response", r.describe() + ", " + std::to_string(bits) + "-bit, every code",
              "codes 0 … " + std::to_string(static_cast<int>(full)), "the code itself (decode then encode)",
              sci(worst) + " codes", kNone, "< 1e-9 codes; 0 upper, full lower, the rest exact",
              worst < 1e-9 && boundsOk});
    }
  }
  // The sRGB knee: the standard's constants make the two pieces meet to ~1e-7 relative (not exactly).
  const auto s = CameraResponse::srgb();
  const double jump = std::abs(s.toLinear(std::nextafter(0.04045, 1.0)) - s.toLinear(0.04045)) / (0.04045 / 12.92);
  record({"photometry/response", "sRGB knee e = 0.04045", "e and its next double", "IEC 61966-2-1 pieces meet",
          sci(jump) + " relative step", kNone, "< 1e-6 (the standard's rounded constants)", jump < 1e-6});
}

TEST(StabilityPhotometry, ExposuresAndGainsAtTheirLimits) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  double worst = 0;
  int cases = 0;
  bool ok = true;
  for (double t : {1e-9, 1e-6, 1.0 / 8000, 1.0, 1e4})
    for (double g : {kMinGain, 1.0, kMaxGain})
      for (double n : {0.95, 2.0, 64.0}) {
        const Exposure e{t, g, 1, n};
        const double l = 1234.5;
        auto sig = signalFromLuminance(l, e, cal);
        auto back = sig ? luminanceFromSignal_cdm2({*sig, Bound::Exact}, e, cal) : Result<Bounded>(sig.error());
        ++cases;
        if (!back) {
          ok = false;
          continue;
        }
        worst = std::max(worst, std::abs(back->value / l - 1));
      }
  record({"photometry/exposure", "luminance → signal → luminance", "t 1 ns … 3 h, gain 1e-3 … 1e4, N 0.95 … 64",
          "the luminance itself", sci(worst) + " relative (" + std::to_string(cases) + " cases)", kNone, "< 1e-15",
          ok && worst < 1e-15});
  struct Bad {
    const char* name;
    Exposure e;
  };
  const Bad bad[] = {{"zero exposure", {0, 1, 1, 2}},
                     {"negative exposure", {-1e-3, 1, 1, 2}},
                     {"NaN exposure", {kNaN, 1, 1, 2}},
                     {"infinite exposure", {kInf, 1, 1, 2}},
                     {"gain below 1e-3", {0.01, 9e-4, 1, 2}},
                     {"gain above 1e4", {0.01, 1.1e4, 1, 2}},
                     {"NaN digital gain", {0.01, 1, kNaN, 2}},
                     {"zero f-number", {0.01, 1, 1, 0}},
                     {"product overflows", {1e300, 1e4, 1e4, 1e-5}},
                     {"product underflows", {1e-300, 1e-3, 1e-3, 1e30}}};
  for (const Bad& b : bad) {
    auto r = signalFromLuminance(100, b.e, cal);
    record({"photometry/exposure", b.name, "signalFromLuminance(100 cd/m²)", "must refuse with the input's name",
            outcome(r), kNone, "refused", !r.ok()});
  }
  // A clipped pixel at a huge exposure: still a finite lower bound.
  auto lower = luminanceFromCode_cdm2(255, PixelEncoding{}, Exposure{1e4, kMaxGain, 1, 0.95}, cal);
  record({"photometry/exposure", "clipped pixel, longest exposure", "code 255, t 1e4 s, gain 1e4", "a lower bound",
          lower ? sci(lower->value) + " cd/m², " + std::string(toString(lower->bound)) : outcome(lower), kNone,
          "finite, > 0, lower bound",
          lower && lower->bound == Bound::Lower && lower->value > 0 && std::isfinite(lower->value)});
}

// The light's colour from a face at its extremes (§13): a monochromatic light (the face black in two channels), one
// channel 1e-300 of the others, the white balance at its gain limits, a skin with a zero channel, NaN.
TEST(StabilityPhotometry, FaceColourAtTheExtremes) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  const Exposure e{1e-3, 1, 1, 2};
  FaceShadingFit fit;
  fit.directIntensity = 100;
  fit.colourKnown = true;
  struct Case {
    const char* name;
    Vec3 direct, ambient;
  };
  for (const Case& c : {Case{"monochromatic red light", Vec3(1, 0, 0), Vec3(1, 0, 0)},
                        Case{"blue channel 1e-300 of the others", Vec3(1, 1, 1e-300), Vec3(1, 1, 1e-300)},
                        Case{"black ambient", Vec3(1, 0.8, 0.6), Vec3(0, 0, 0)}}) {
    fit.lightColour = c.direct;
    fit.ambientColour = c.ambient;
    auto a = absoluteFaceLight(fit, e, cal);
    const bool finite = a && a->directColourRgb.allFinite() && a->ambientColourRgb.allFinite() &&
                        std::isfinite(a->directCct.cct_K) && std::isfinite(a->directCctSigma_K);
    record({"photometry/face colour", c.name, "the fit's relative RGB", "no CCT off the locus, said; lux kept",
            a ? "direct " + sci(a->directCct.cct_K) + " K; " + (a->colourNote.empty() ? "no note" : a->colourNote)
              : outcome(a),
            kNone, "accepted, finite, a note where a CCT is missing",
            finite && (a->directCct.cct_K > 0 || !a->colourNote.empty()) && a->directIlluminance_lux.value > 0});
  }
  fit.lightColour = Vec3(1, 0.8, 0.6);
  fit.ambientColour = Vec3(0.6, 0.8, 1);
  for (const double g : {kMinGain, kMaxGain}) {
    auto a = absoluteFaceLight(fit, e, cal, {}, WhiteBalanceGains{g, g});
    record({"photometry/face colour", "white-balance gains at " + sci(g), "warm direct, blue ambient",
            "finite or off the locus, said", a ? sci(a->directCct.cct_K) + " K" : outcome(a), kNone, "finite",
            a && std::isfinite(a->directCct.cct_K) && std::isfinite(a->ambientCctSigma_K)});
  }
  SkinColourPrior bad;
  bad.tint.y() = 0;
  auto refused = absoluteFaceLight(fit, e, cal, {}, {}, bad);
  record({"photometry/face colour", "skin with a zero channel", "tint (·, 0, ·)", "must refuse", outcome(refused),
          kNone, "refused", !refused.ok()});
  fit.lightColour = Vec3(1, kNaN, 1);
  auto nan = absoluteFaceLight(fit, e, cal);
  record({"photometry/face colour", "NaN in the fit's colour", "(1, NaN, 1)", "must refuse", outcome(nan), kNone,
          "refused", !nan.ok()});
}

TEST(StabilityPhotometry, FaceLightAtZeroAndTinyAlbedo) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  FaceShadingFit fit;
  fit.directIntensity = 100;
  const Exposure e{1e-3, 1, 1, 2};
  auto zero = absoluteFaceLight(fit, e, cal, AlbedoPrior{0, 0});
  record({"photometry/face", "zero albedo prior", "s 100 levels, ρ̄ = 0", "must refuse (no light follows)",
          outcome(zero), kNone, "refused", !zero.ok()});
  auto tiny = absoluteFaceLight(fit, e, cal, AlbedoPrior{1e-9, 0});
  record({"photometry/face", "albedo 1e-9", "s 100 levels", "π s/(F k ρ̄)",
          tiny ? sci(tiny->directIlluminance_lux.value) + " lux" : outcome(tiny), kNone, "finite",
          tiny && std::isfinite(tiny->directIlluminance_lux.value)});
  fit.directIntensity = 0;
  auto dark = absoluteFaceLight(fit, e, cal);
  record(
      {"photometry/face", "no direct light", "s = 0", "0 lux, finite σ",
       dark ? sci(dark->directIlluminance_lux.value) + " ± " + sci(dark->directIlluminance_lux.sigma) : outcome(dark),
       kNone, "0 and finite",
       dark && dark->directIlluminance_lux.value == 0 && std::isfinite(dark->directIlluminance_lux.sigma)});
}

TEST(StabilityPhotometry, CctOfPrimariesAndOffLocusColours) {
  const struct {
    const char* name;
    Vec3 rgb;
  } cases[] = {{"pure blue", {0, 0, 1}},
               {"pure red", {1, 0, 0}},
               {"pure green", {0, 1, 0}},
               {"magenta", {1, 0, 1}},
               {"near-black grey", {1e-300, 1e-300, 1e-300}},
               {"one channel 1e-12", {1e-12, 1, 1}}};
  for (const auto& c : cases) {
    auto r = cctOfCameraRgb_K(c.rgb, WhiteBalanceGains{});
    const bool finite = r && std::isfinite(r->cct_K) && std::isfinite(r->duv);
    const bool grey = c.rgb.x() == c.rgb.y() && c.rgb.y() == c.rgb.z();
    record({"photometry/colour", std::string("CCT of ") + c.name,
            "linear sRGB (" + sci(c.rgb.x()) + ", " + sci(c.rgb.y()) + ", " + sci(c.rgb.z()) + ")",
            grey ? "D65's 6504 K, in range" : "flagged out of range (|Duv| > 0.05) or refused",
            r ? sci(r->cct_K) + " K, Duv " + sci(r->duv) + (r->inRange ? ", in range" : ", " + r->note) : outcome(r),
            kNone, grey ? "in range, 6504 ± 5 K" : "finite and flagged",
            grey ? finite && r->inRange && std::abs(r->cct_K - 6504) < 5 : (!r || (finite && !r->inRange))});
  }
}

TEST(StabilityPhotometry, DeltaE2000WrapAndNeutrals) {
  // Sharma, Wu & Dalal 2005 pairs 9–15: hues on either side of 0°/180°, where the mean hue and Δh′ rules switch.
  const struct {
    Vec3 a, b;
    double de;
  } wrap[] = {{{50, 2.49, -0.001}, {50, -2.49, 0.0009}, 7.1792}, {{50, 2.49, -0.001}, {50, -2.49, 0.0010}, 7.1792},
              {{50, 2.49, -0.001}, {50, -2.49, 0.0011}, 7.2195}, {{50, 2.49, -0.001}, {50, -2.49, 0.0012}, 7.2195},
              {{50, -0.001, 2.49}, {50, 0.0009, -2.49}, 4.8045}, {{50, -0.001, 2.49}, {50, 0.0010, -2.49}, 4.8045},
              {{50, -0.001, 2.49}, {50, 0.0011, -2.49}, 4.7461}};
  double worst = 0;
  for (const auto& w : wrap) worst = std::max(worst, std::abs(deltaE2000(w.a, w.b) - w.de));
  record({"photometry/colour", "ΔE2000 at the hue wrap", "Sharma et al. pairs 9–15", "their Table 1 (4 decimals)",
          sci(worst), kNone, "≤ 5e-5 (rounding)", worst <= 5.0001e-5});
  const double neutral = deltaE2000({50, 0, 0}, {50, 0, 0});
  const double oneNeutral = deltaE2000({50, 0, 0}, {50, -1, 2});
  const double tinyChroma = deltaE2000({50, 1e-300, 0}, {50, 0, -1e-300});
  record({"photometry/colour", "ΔE2000 with C′ = 0", "identical greys; grey vs (−1, 2); chroma 1e-300",
          "0; 2.3669 (pair 7); ~0", sci(neutral) + "; " + sci(oneNeutral) + "; " + sci(tinyChroma), kNone,
          "exact 0, pair 7 to 5e-5, finite ≈ 0",
          neutral == 0 && std::abs(oneNeutral - 2.3669) <= 5e-5 && std::isfinite(tinyChroma) && tinyChroma < 1e-6});
  // CIELAB's knee at Y/Yn = 216/24389 (L* = 8): both pieces meet exactly with the rational constants.
  const Vec3 w = d65WhiteXyz();
  const double k = 216.0 / 24389.0;
  const double step = std::abs(xyzToLab(w * std::nextafter(k, 1.0)).x() - xyzToLab(w * k).x());
  record({"photometry/colour", "CIELAB knee L* = 8", "Y/Yn = 216/24389 and its next double", "continuous", sci(step),
          kNone, "< 1e-12", step < 1e-12});
}

TEST(StabilityPhotometry, SunAtTheHorizonAndShadowEdges) {
  auto m0 = airMassKastenYoung(0);
  auto m5 = airMassKastenYoung(degToRad(-5));
  auto m7 = airMassKastenYoung(degToRad(-7));
  record({"photometry/daylight", "Kasten–Young air mass at 0°, −5°, −7°", "elevation",
          "37.9196 at 0°; finite at −5°; "
          "refused below −5.58°",
          (m0 ? sci(*m0) : outcome(m0)) + "; " + (m5 ? sci(*m5) : outcome(m5)) + "; " + outcome(m7), kNone,
          "as the reference", m0 && std::abs(*m0 - 37.9196) < 1e-4 && m5 && std::isfinite(*m5) && !m7});
  auto low = clearSkyIlluminance(1e-9);
  auto down = clearSkyIlluminance(degToRad(-90));
  record({"photometry/daylight", "IES sun at 1e-9 rad and at the nadir", "elevation", "finite ≥ 0; zeros",
          (low ? sci(low->directNormal_lux) : outcome(low)) + " lux; " +
              (down ? sci(down->globalHorizontal_lux) : outcome(down)),
          kNone, "finite, ≥ 0",
          low && std::isfinite(low->directNormal_lux) && low->directNormal_lux >= 0 && down &&
              down->globalHorizontal_lux == 0});
  const struct {
    const char* name;
    double sun, h, sky;
    double want;  // NaN: refused
  } rows[] = {{"sun down", 1e5, -0.1, 1e4, 1},
              {"no sun", 0, 0.5, 1e4, 1},
              {"no sky", 1e5, 0.5, 0, 0},
              {"nothing", 0, 0.5, 0, kNaN},
              {"sun grazing 1e-12 rad", 1e5, 1e-12, 1e4, 1e4 / (1e4 + 1e5 * std::sin(1e-12))},
              {"huge sun", 1e300, 0.5, 1, 0},
              {"NaN sky", 1e5, 0.5, kNaN, kNaN}};
  for (const auto& r : rows) {
    auto v = shadowDarkeningRatio(r.sun, r.h, r.sky);
    const bool ok = std::isnan(r.want) ? !v.ok() : (v.ok() && std::abs(*v - r.want) <= 1e-15 && *v >= 0 && *v <= 1);
    record({"photometry/shadow", r.name, "sun " + sci(r.sun) + " lux, h " + sci(r.h) + ", sky " + sci(r.sky),
            std::isnan(r.want) ? "must refuse" : "E_sky/(E_sky + E_dn sin h) = " + sci(r.want),
            v ? sci(*v) : outcome(v), kNone, std::isnan(r.want) ? "refused" : "within 1e-15, in [0, 1]", ok});
  }
}

}  // namespace
}  // namespace facelight::photometry
