#include "facelight/photometry/colour.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace facelight::photometry {
namespace {

constexpr double kLabEpsilon = 216.0 / 24389.0;  // CIE 15:2004: (6/29)³
constexpr double kLabKappa = 24389.0 / 27.0;     // (29/3)³

std::string kelvin(double t) { return std::to_string(static_cast<long long>(std::lround(t))) + " K"; }

double labF(double t) { return t > kLabEpsilon ? std::cbrt(t) : (kLabKappa * t + 16) / 116; }
double labFInverse(double f) {
  const double f3 = f * f * f;
  return f3 > kLabEpsilon ? f3 : (116 * f - 16) / kLabKappa;
}

// IEC 61966-2-1 transfer, odd-extended so that out-of-gamut (negative) values round-trip.
double srgbDecode(double e) {
  const double a = std::abs(e);
  const double l = a <= 0.04045 ? a / 12.92 : std::pow((a + 0.055) / 1.055, 2.4);
  return std::copysign(l, e);
}
double srgbEncode(double l) {
  const double a = std::abs(l);
  const double e = a <= 0.0031308 ? 12.92 * a : 1.055 * std::pow(a, 1 / 2.4) - 0.055;
  return std::copysign(e, l);
}

double deg(double rad) { return rad * 180.0 / kPi; }
double rad(double d) { return d * kPi / 180.0; }

// Kim et al. 2002 without range checks (callers check).
Chromaticity kim(double t) {
  const double t2 = t * t, t3 = t2 * t;
  const double x = t <= 4000 ? -0.2661239e9 / t3 - 0.2343589e6 / t2 + 0.8776956e3 / t + 0.179910
                             : -3.0258469e9 / t3 + 2.1070379e6 / t2 + 0.2226347e3 / t + 0.240390;
  const double x2 = x * x, x3 = x2 * x;
  double y;
  if (t <= 2222)
    y = -1.1063814 * x3 - 1.34811020 * x2 + 2.18555832 * x - 0.20219683;
  else if (t <= 4000)
    y = -0.9549476 * x3 - 1.37418593 * x2 + 2.09137015 * x - 0.16748867;
  else
    y = 3.0817580 * x3 - 5.87338670 * x2 + 3.75112997 * x - 0.37001483;
  return {x, y};
}

Status finiteXy(const Chromaticity& c) {
  if (!std::isfinite(c.x) || !std::isfinite(c.y)) return makeError("chromaticity is not finite");
  return {};
}

}  // namespace

Mat3 linearSrgbToXyzMatrix() {
  Mat3 m;
  m << 0.4124, 0.3576, 0.1805,  //
      0.2126, 0.7152, 0.0722,   //
      0.0193, 0.1192, 0.9505;
  return m;
}

Vec3 d65WhiteXyz() { return linearSrgbToXyzMatrix() * Vec3::Ones(); }
Vec3 linearSrgbToXyz(const Vec3& rgb) { return linearSrgbToXyzMatrix() * rgb; }
Vec3 xyzToLinearSrgb(const Vec3& xyz) {
  static const Mat3 inv = linearSrgbToXyzMatrix().inverse();
  return inv * xyz;
}

Result<Chromaticity> chromaticityOf(const Vec3& xyz) {
  if (!xyz.allFinite()) return makeError("XYZ is not finite");
  const double s = xyz.sum();
  if (!(s > 0)) return makeError("X + Y + Z = " + std::to_string(s) + ": no chromaticity (black or negative)");
  return Chromaticity{xyz.x() / s, xyz.y() / s};
}

Result<Vec3> xyzOf(const Chromaticity& c, double Y) {
  if (auto s = finiteXy(c); !s) return s.error();
  if (!std::isfinite(Y)) return makeError("Y is not finite");
  if (!(c.y > 0)) return makeError("chromaticity y = " + std::to_string(c.y) + " must be > 0");
  return Vec3(c.x * Y / c.y, Y, (1 - c.x - c.y) * Y / c.y);
}

Vec2 uv1960(const Chromaticity& c) {
  const double d = -2 * c.x + 12 * c.y + 3;
  return {4 * c.x / d, 6 * c.y / d};
}

Result<double> planckianDuv(const Chromaticity& c) {
  if (auto s = finiteXy(c); !s) return s.error();
  const Vec2 p = uv1960(c);
  auto dist2 = [&](double mired) { return (uv1960(kim(1e6 / mired)) - p).squaredNorm(); };
  // Coarse in mired (1667–25000 K is 40–600 mired), then golden section around the best.
  double best = 40, bestD = dist2(40);
  for (double m = 40; m <= 600; m += 1) {
    const double d = dist2(m);
    if (d < bestD) bestD = d, best = m;
  }
  double lo = std::max(40.0, best - 1), hi = std::min(600.0, best + 1);
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 60; ++i) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if (dist2(a) < dist2(b))
      hi = b;
    else
      lo = a;
  }
  const double m = (lo + hi) / 2;
  const Vec2 q = uv1960(kim(1e6 / m));
  // Sign: above the locus (towards +v, green) is positive.
  const Vec2 tangent = uv1960(kim(1e6 / std::min(600.0, m + 0.5))) - uv1960(kim(1e6 / std::max(40.0, m - 0.5)));
  Vec2 normal(-tangent.y(), tangent.x());
  if (normal.y() < 0) normal = -normal;
  const double d = (p - q).norm();
  return (p - q).dot(normal) >= 0 ? d : -d;
}

namespace {
Result<Cct> finishCct(const Chromaticity& c, double t, double lo, double hi, const char* who) {
  Cct r;
  r.cct_K = t;
  auto duv = planckianDuv(c);
  if (!duv) return duv.error();
  r.duv = *duv;
  if (std::abs(r.duv) > kMaxCctDuv) {
    r.note = "Duv " + std::to_string(r.duv) + " is beyond ±" + std::to_string(kMaxCctDuv) +
             ": too far from the Planckian locus for a CCT";
  } else if (!(r.cct_K >= lo && r.cct_K <= hi)) {
    r.note = "CCT " + kelvin(r.cct_K) + " is outside " + who + "'s range " + kelvin(lo) + "–" + kelvin(hi);
  }
  r.inRange = r.note.empty();
  return r;
}
}  // namespace

Result<Cct> cctMcCamy_K(const Chromaticity& c) {
  if (auto s = finiteXy(c); !s) return s.error();
  if (std::abs(c.y - 0.1858) < 1e-12) return makeError("y = 0.1858 is McCamy's epicentre: no CCT");
  const double n = (c.x - 0.3320) / (c.y - 0.1858);
  return finishCct(c, -449 * n * n * n + 3525 * n * n - 6823.3 * n + 5520.33, kMcCamyMin_K, kMcCamyMax_K, "McCamy");
}

Result<Cct> cctHernandezAndres_K(const Chromaticity& c) {
  if (auto s = finiteXy(c); !s) return s.error();
  if (std::abs(c.y - 0.1735) < 1e-12) return makeError("y = 0.1735 is the epicentre: no CCT");
  const double n = (c.x - 0.3366) / (c.y - 0.1735);
  const double t = -949.86315 + 6253.80338 * std::exp(-n / 0.92159) + 28.70599 * std::exp(-n / 0.20039) +
                   0.00004 * std::exp(-n / 0.07125);
  if (!std::isfinite(t)) return makeError("Hernández-Andrés CCT overflows (chromaticity far from the locus)");
  return finishCct(c, t, kHernandezAndresMin_K, kHernandezAndresMax_K, "Hernández-Andrés");
}

Result<Cct> cct_K(const Chromaticity& c, CctMethod method) {
  if (method == CctMethod::HernandezAndres) return cctHernandezAndres_K(c);
  auto m = cctMcCamy_K(c);
  if (method == CctMethod::McCamy || !m || m->cct_K <= kCctAutoSwitch_K) return m;
  return cctHernandezAndres_K(c);
}

Result<Cct> cctOfCameraRgb_K(const Vec3& balanced, const WhiteBalanceGains& wb, const Mat3& cameraToXyz,
                             CctMethod method) {
  if (!balanced.allFinite() || balanced.minCoeff() < 0) return makeError("RGB must be finite and ≥ 0");
  if (!(balanced.maxCoeff() > 0)) return makeError("RGB is black: no colour temperature");
  if (!cameraToXyz.allFinite()) return makeError("camera-to-XYZ matrix is not finite");
  auto raw = removeWhiteBalance(balanced, wb);
  if (!raw) return raw.error();
  auto xy = chromaticityOf(cameraToXyz * *raw);
  if (!xy) return xy.error();
  return cct_K(*xy, method);
}

Result<Chromaticity> planckianChromaticity(double t) {
  if (!std::isfinite(t) || t < 1667 || t > 25000)
    return makeError("Planckian locus (Kim et al. 2002): T = " + std::to_string(t) + " K is outside 1667–25000 K");
  return kim(t);
}

Result<Chromaticity> daylightChromaticity(double t) {
  if (!std::isfinite(t) || t < 4000 || t > 25000)
    return makeError("CIE daylight locus: T = " + std::to_string(t) + " K is outside 4000–25000 K");
  const double t2 = t * t, t3 = t2 * t;
  const double x = t <= 7000 ? -4.6070e9 / t3 + 2.9678e6 / t2 + 0.09911e3 / t + 0.244063
                             : -2.0064e9 / t3 + 1.9018e6 / t2 + 0.24748e3 / t + 0.237040;
  return Chromaticity{x, -3.000 * x * x + 2.870 * x - 0.275};
}

namespace {
Result<Vec3> linearSrgbOfUnitLuminance(const Result<Chromaticity>& c) {
  if (!c) return c.error();
  auto xyz = xyzOf(*c, 1);
  if (!xyz) return xyz.error();
  return xyzToLinearSrgb(*xyz);
}
}  // namespace

Result<Vec3> blackbodyLinearSrgb(double t) { return linearSrgbOfUnitLuminance(planckianChromaticity(t)); }
Result<Vec3> daylightLinearSrgb(double t) { return linearSrgbOfUnitLuminance(daylightChromaticity(t)); }

Result<WhiteBalanceGains> whiteBalanceGainsForCct(double t) {
  auto rgb = std::isfinite(t) && t < 4000 ? blackbodyLinearSrgb(t) : daylightLinearSrgb(t);
  if (!rgb) return rgb.error();
  if (!(rgb->x() > 0 && rgb->z() > 0))
    return makeError("T = " + std::to_string(t) + " K has a non-positive sRGB channel: no gains neutralise it");
  WhiteBalanceGains g{rgb->y() / rgb->x(), rgb->y() / rgb->z()};
  if (auto s = g.validate(); !s) return s.error();
  return g;
}

Vec3 xyzToLab(const Vec3& xyz, const Vec3& white) {
  const double fx = labF(xyz.x() / white.x()), fy = labF(xyz.y() / white.y()), fz = labF(xyz.z() / white.z());
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

Vec3 labToXyz(const Vec3& lab, const Vec3& white) {
  const double fy = (lab.x() + 16) / 116, fx = fy + lab.y() / 500, fz = fy - lab.z() / 200;
  const double yr = lab.x() > kLabKappa * kLabEpsilon ? fy * fy * fy : lab.x() / kLabKappa;
  return {labFInverse(fx) * white.x(), yr * white.y(), labFInverse(fz) * white.z()};
}

Vec3 srgbToLab(const Vec3& e) {
  const Vec3 lin(srgbDecode(e.x()), srgbDecode(e.y()), srgbDecode(e.z()));
  return xyzToLab(linearSrgbToXyz(lin));
}

Vec3 labToSrgb(const Vec3& lab) {
  const Vec3 lin = xyzToLinearSrgb(labToXyz(lab));
  return {srgbEncode(lin.x()), srgbEncode(lin.y()), srgbEncode(lin.z())};
}

double deltaE2000(const Vec3& lab1, const Vec3& lab2, double kL, double kC, double kH) {
  // Sharma, Wu & Dalal 2005, eqs. (1)–(17).
  const double L1 = lab1.x(), a1 = lab1.y(), b1 = lab1.z(), L2 = lab2.x(), a2 = lab2.y(), b2 = lab2.z();
  const double c1 = std::hypot(a1, b1), c2 = std::hypot(a2, b2);
  const double cBar = (c1 + c2) / 2, cBar7 = std::pow(cBar, 7), p25 = std::pow(25.0, 7);
  const double g = 0.5 * (1 - std::sqrt(cBar7 / (cBar7 + p25)));
  const double ap1 = (1 + g) * a1, ap2 = (1 + g) * a2;
  const double cp1 = std::hypot(ap1, b1), cp2 = std::hypot(ap2, b2);
  auto hue = [](double b, double ap) {
    if (b == 0 && ap == 0) return 0.0;
    double h = deg(std::atan2(b, ap));
    return h < 0 ? h + 360 : h;
  };
  const double hp1 = hue(b1, ap1), hp2 = hue(b2, ap2);
  const double dL = L2 - L1, dC = cp2 - cp1;
  double dh = 0;
  if (cp1 * cp2 != 0) {
    dh = hp2 - hp1;
    if (dh > 180)
      dh -= 360;
    else if (dh < -180)
      dh += 360;
  }
  const double dH = 2 * std::sqrt(cp1 * cp2) * std::sin(rad(dh / 2));
  const double lBar = (L1 + L2) / 2, cpBar = (cp1 + cp2) / 2;
  double hBar = hp1 + hp2;
  if (cp1 * cp2 != 0) {
    if (std::abs(hp1 - hp2) <= 180)
      hBar = (hp1 + hp2) / 2;
    else if (hp1 + hp2 < 360)
      hBar = (hp1 + hp2 + 360) / 2;
    else
      hBar = (hp1 + hp2 - 360) / 2;
  }
  const double t = 1 - 0.17 * std::cos(rad(hBar - 30)) + 0.24 * std::cos(rad(2 * hBar)) +
                   0.32 * std::cos(rad(3 * hBar + 6)) - 0.20 * std::cos(rad(4 * hBar - 63));
  const double dTheta = 30 * std::exp(-std::pow((hBar - 275) / 25, 2));
  const double cpBar7 = std::pow(cpBar, 7);
  const double rc = 2 * std::sqrt(cpBar7 / (cpBar7 + p25));
  const double l50 = (lBar - 50) * (lBar - 50);
  const double sl = 1 + 0.015 * l50 / std::sqrt(20 + l50), sc = 1 + 0.045 * cpBar, sh = 1 + 0.015 * cpBar * t;
  const double rt = -std::sin(rad(2 * dTheta)) * rc;
  const double l = dL / (kL * sl), c = dC / (kC * sc), h = dH / (kH * sh);
  return std::sqrt(std::max(0.0, l * l + c * c + h * h + rt * c * h));
}

}  // namespace facelight::photometry
