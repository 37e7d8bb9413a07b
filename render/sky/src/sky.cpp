#include "facelight/render/sky.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "facelight/render/sh_projection.hpp"

namespace facelight::sky {
namespace {

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Gauss–Legendre quadrature of a cosine-weighted integral over the upper hemisphere (z in [0, 1]).
template <class F>
Vec3 upperHemisphereCosineIntegral(F&& f) {
  std::vector<double> x, w;
  sh::gaussLegendreNodes(32, x, w);
  const int nPhi = 64;
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double z = 0.5 * (x[i] + 1);
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    for (int j = 0; j < nPhi; ++j) {
      const double phi = 2 * kPi * (j + 0.5) / nPhi;
      sum += (0.5 * w[i] * (2 * kPi / nPhi) * z) * f(Vec3(s * std::cos(phi), s * std::sin(phi), z));
    }
  }
  return sum;
}

}  // namespace

PerezCoefficients perezLuminance(double t) {
  return {0.1787 * t - 1.4630, -0.3554 * t + 0.4275, -0.0227 * t + 5.3251, 0.1206 * t - 2.5771, -0.0670 * t + 0.3703};
}
PerezCoefficients perezX(double t) {
  return {-0.0193 * t - 0.2592, -0.0665 * t + 0.0008, -0.0004 * t + 0.2125, -0.0641 * t - 0.8989, -0.0033 * t + 0.0452};
}
PerezCoefficients perezY(double t) {
  return {-0.0167 * t - 0.2608, -0.0950 * t + 0.0092, -0.0079 * t + 0.2102, -0.0441 * t - 1.6537, -0.0109 * t + 0.0529};
}

double perez(const PerezCoefficients& p, double cosTheta, double gamma) {
  const double cg = std::cos(gamma);
  return (1 + p.a * std::exp(p.b / cosTheta)) * (1 + p.c * std::exp(p.d * gamma) + p.e * cg * cg);
}

XyY zenith(double t, double ts) {
  const double chi = (4.0 / 9.0 - t / 120.0) * (kPi - 2 * ts);
  XyY z;
  z.luminance = (4.0453 * t - 4.9710) * std::tan(chi) - 0.2155 * t + 2.4192;
  const double t2 = t * t, s1 = ts, s2 = ts * ts, s3 = ts * ts * ts;
  z.x = t2 * (0.00166 * s3 - 0.00375 * s2 + 0.00209 * s1) +
        t * (-0.02903 * s3 + 0.06377 * s2 - 0.03202 * s1 + 0.00394) +
        (0.11693 * s3 - 0.21196 * s2 + 0.06052 * s1 + 0.25886);
  z.y = t2 * (0.00275 * s3 - 0.00610 * s2 + 0.00317 * s1) +
        t * (-0.04214 * s3 + 0.08970 * s2 - 0.04153 * s1 + 0.00516) +
        (0.15346 * s3 - 0.26756 * s2 + 0.06670 * s1 + 0.26688);
  return z;
}

Vec3 xyYToLinearRgb(const XyY& c) {
  if (!(c.y > 1e-9) || !std::isfinite(c.luminance)) return Vec3::Zero();
  const double big = c.luminance / c.y;
  const double X = c.x * big, Y = c.luminance, Z = std::max(0.0, 1 - c.x - c.y) * big;
  // IEC 61966-2-1 (sRGB) XYZ → linear RGB, D65.
  const Vec3 rgb(3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z, -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z,
                 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z);
  return rgb.cwiseMax(0.0);
}

double luminanceOf(const Vec3& rgb) { return 0.2126 * rgb.x() + 0.7152 * rgb.y() + 0.0722 * rgb.z(); }

double airMass(double sunZenith) {
  const double zDeg = std::min(radToDeg(sunZenith), 90.0);
  return 1 / (std::cos(degToRad(zDeg)) + 0.50572 * std::pow(96.07995 - zDeg, -1.6364));
}

Vec3 sunIlluminanceClear(double t, double sunZenith) {
  const double m = airMass(sunZenith);
  const double beta = 0.04608 * t - 0.04586;
  const double lambda[3] = {0.61, 0.55, 0.465};
  Vec3 e;
  for (int k = 0; k < 3; ++k) {
    const double tauR = 0.008735 * std::pow(lambda[k], -4.08);
    const double tauA = beta * std::pow(lambda[k], -1.3);
    e[k] = kExtraterrestrialIlluminance * std::exp(-m * (tauR + tauA));
  }
  return e;
}

Result<Sky> Sky::create(const SkyParams& params) {
  if (!params.sunDirection.allFinite() || params.sunDirection.norm() < 1e-12) {
    return makeError("sky::Sky: sun direction must be finite and non-zero");
  }
  if (!std::isfinite(params.turbidity)) return makeError("sky::Sky: turbidity is not finite");
  if (!(params.groundAlbedo >= 0 && params.groundAlbedo <= 1)) {
    return makeError("sky::Sky: ground albedo " + std::to_string(params.groundAlbedo) + " outside [0, 1]");
  }
  Sky s;
  s.params_ = params;
  s.sun_ = params.sunDirection.normalized();
  const double t = std::clamp(params.turbidity, kMinTurbidity, kMaxTurbidity);
  s.diag_.turbidityUsed = t;
  s.diag_.turbidityClamped = t != params.turbidity;
  s.diag_.turbidityExtrapolated = t < kFitMinTurbidity || t > kFitMaxTurbidity;
  const double elevation = std::asin(std::clamp(s.sun_.z(), -1.0, 1.0));
  s.diag_.sunElevation = elevation;
  if (elevation >= 0) {
    s.diag_.sunState = SunState::Day;
    s.diag_.twilightFactor = 1;
  } else {
    s.diag_.sunState = elevation >= kTwilightElevation ? SunState::Twilight : SunState::Night;
    s.diag_.twilightFactor = smoothstep((elevation - kTwilightElevation) / -kTwilightElevation);
  }
  s.sunZenithModel_ = std::clamp(std::acos(std::clamp(s.sun_.z(), -1.0, 1.0)), 0.0, kPi / 2);
  s.pY_ = perezLuminance(t);
  s.px_ = perezX(t);
  s.py_ = perezY(t);
  s.zenith_ = zenith(t, s.sunZenithModel_);
  s.normY_ = perez(s.pY_, 1.0, s.sunZenithModel_);
  s.normx_ = perez(s.px_, 1.0, s.sunZenithModel_);
  s.normy_ = perez(s.py_, 1.0, s.sunZenithModel_);
  if (params.condition == SkyCondition::Clear && elevation >= 0) {
    s.sunIlluminance_ = sunIlluminanceClear(t, s.sunZenithModel_);
  }
  s.skyHorizontal_ = upperHemisphereCosineIntegral([&s](const Vec3& d) { return s.upperRadiance(d); });
  const Vec3 sunOnGround = s.sunIlluminance_ * std::max(0.0, s.sun_.z());
  s.ground_ = params.groundAlbedo / kPi * (s.skyHorizontal_ + sunOnGround);
  return s;
}

XyY Sky::modelXyY(const Vec3& dirIn) const {
  const Vec3 dir = dirIn.normalized();
  const double cosTheta = std::max(dir.z(), 1e-6);
  if (params_.condition == SkyCondition::Overcast) {
    const double sinE = std::max(0.0, std::sin(diag_.sunElevation));
    const double lz = 0.123 + 8.6 * sinE;
    return {0.3127, 0.3290, lz * (1 + 2 * cosTheta) / 3};
  }
  // γ, the view–sun angle, by atan2 (no acos of a dot product > 1 at the sun itself). Below the horizon the
  // model sun sits on the horizon at the sun's azimuth (θs clamped to 90°).
  Vec3 sm = sun_;
  if (sun_.z() < 0) {
    const double h = std::hypot(sun_.x(), sun_.y());
    sm = h > 0 ? Vec3(sun_.x() / h, sun_.y() / h, 0.0) : Vec3(0, 1, 0);
  }
  const double gamma = angleBetween(dir, sm);
  XyY c;
  c.luminance = zenith_.luminance * perez(pY_, cosTheta, gamma) / normY_;
  c.x = zenith_.x * perez(px_, cosTheta, gamma) / normx_;
  c.y = zenith_.y * perez(py_, cosTheta, gamma) / normy_;
  return c;
}

Vec3 Sky::upperRadiance(const Vec3& dir) const {
  XyY c = modelXyY(dir);
  c.luminance = std::max(0.0, c.luminance) * diag_.twilightFactor;
  return xyYToLinearRgb(c);
}

Vec3 Sky::radiance(const Vec3& dir) const {
  const Vec3 floor = Vec3::Constant(kNightLuminance);
  // The ground under the night floor's sky (E = π·floor) adds ρ·floor: the floor stays continuous.
  if (!(dir.z() > 0)) return ground_ + floor * params_.groundAlbedo;
  return upperRadiance(dir) + floor;
}

double Sky::sunSolidAngle() const { return 2 * kPi * (1 - std::cos(kSunAngularRadius)); }

}  // namespace facelight::sky
