#include "facelight/synth/ground_render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <utility>

#include "facelight/render/sh_coeffs.hpp"
#include "facelight/render/sky.hpp"
#include "facelight/render/sky_lighting.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace facelight::synth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kInvPi = 1.0 / kPi;
constexpr double kSurfaceOffset_m = 1e-6;  // shadow rays start this far off the surface, along its normal

// ---- deterministic hashing (splitmix64, Steele, Lea & Flood 2014): the same numbers on every platform ------------
constexpr std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
/// [0, 1) from the top 53 bits.
constexpr double unitFromHash(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }
std::uint64_t hash3(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return splitmix64(splitmix64(splitmix64(seed) ^ a) ^ b);
}

class Stream {
 public:
  explicit Stream(std::uint64_t seed) : state_(seed) {}
  double uniform() { return unitFromHash(splitmix64(state_++ * 0x2545F4914F6CDD1Dull + 1)); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

bool finite3(const Vec3& v) { return v.allFinite(); }

/// Φ⁻¹(p) for p ∈ (0, 1): P. J. Acklam's rational approximation (2003; relative error < 1.15e-9), a log and a
/// square root only in the tails (p < 0.02425 or p > 0.97575).
double inverseNormalCdf(double p) {
  constexpr double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                           1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  constexpr double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02, 6.680131188771972e+01,
                           -1.328068155288572e+01};
  constexpr double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                           -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  constexpr double d[4] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double lo = 0.02425;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - lo) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    return -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// ---- SH, bands 0..2, Condon–Shortley phase (conventions.hpp); the basis as sh::evalBasis, unrolled ---------------
// Y00 = 1/(2√π); Y1m = √(3/4π)·(−y, z, −x); Y2,−2 = ½√(15/π) xy, Y2,−1 = −½√(15/π) yz, Y20 = ¼√(5/π)(3z² − 1),
// Y21 = −½√(15/π) xz, Y22 = ¼√(15/π)(x² − y²).
inline void shBasis9(const Vec3& d, std::array<double, 9>& y) {
  constexpr double c0 = 0.28209479177387814, c1 = 0.4886025119029199, c2 = 1.0925484305920792,
                   c20 = 0.31539156525252005, c22 = 0.5462742152960396;
  const double x = d.x(), yy = d.y(), z = d.z();
  y = {c0,
       -c1 * yy,
       c1 * z,
       -c1 * x,
       c2 * x * yy,
       -c2 * yy * z,
       c20 * (3 * z * z - 1),
       -c2 * x * z,
       c22 * (x * x - yy * yy)};
}
inline Vec3 shEval(const std::array<std::array<double, 9>, 3>& c, const Vec3& d) {
  std::array<double, 9> y;
  shBasis9(d, y);
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    double s = 0;
    for (int i = 0; i < 9; ++i)
      s += c[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i)];
    out[k] = s;
  }
  return out;
}

// ---- the scene prepared for one render call -----------------------------------------------------------------------
struct PStone {
  Vec3 c;
  Mat3 M;  // S⁻¹ Rᵀ: marker frame (relative to c) → the unit sphere
  double boundR2 = 0, reff2 = 0, aboveFraction = 0, fadeStart2 = 0, fadeEnd2 = 0, reff = 0;
  Vec3 albedo;
  Vec3 wCam;  // camera centre − c
  double wCam2mR2 = 0;
  // The box on z = 0 that holds the stone's sun shadow: the bounding cube's corners projected along l onto z = 0
  // (a shadowed ground point is a point of the stone moved along −l to z = 0). Empty without a sun.
  double sx0 = kInf, sx1 = -kInf, sy0 = kInf, sy1 = -kInf;
};

struct PTag {
  Vec2 centre;
  double cosYaw = 1, sinYaw = 0, half = 0, width = 0;
  int cells = 0;
  const std::uint8_t* data = nullptr;
  std::size_t step = 0;
};

struct PCard {
  Vec2 centre;
  double cosYaw = 1, sinYaw = 0, half = 0;
  Vec3 albedo;
};

struct PitExit {
  double t = kInf;
  int face = -1;  // 0: wall x0 (normal +x), 1: wall x1 (−x), 2: wall y0 (+y), 3: wall y1 (−y), 4: floor (+z), 5: top
};

enum class Kind { Sky, Ground, Pit, Stone, Void };

// The pit's openness is smooth (a view factor): it is evaluated once per pixel and face, at the first of the pixel's
// samples that meets the face, and reused for its other samples there (4 atan2 each: most of a pit sample's cost).
// The same for the ground's occlusion by the stones.
struct PixelCache {
  std::array<bool, 5> valid{};
  std::array<double, 5> openness{};
  bool groundValid = false;
  double groundOpenness = 1;
};
struct Hit {
  Kind kind = Kind::Sky;
  double t = kInf;
  int index = -1;  // stone index or pit face
};

const std::array<Vec3, 5> kPitNormals = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)};

struct Prepared {
  // camera
  double fx = 1, fy = 1, cx = 0, cy = 0, skew = 0, invFx = 1, invFy = 1;
  std::array<double, 8> k{};
  bool distorted = false;
  Mat3 R;
  Vec3 o;
  // scene
  const SoilTexture* soil = nullptr;
  double invTexel = 1;
  Vec3 soilAlbedo;
  bool trench = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, depth = 0, pitScale = 1;
  std::vector<PStone> stones;
  std::vector<PTag> tags;
  std::vector<PCard> cards;
  // light
  bool sun = false;
  Vec3 l, eSun;
  std::array<std::array<double, 9>, 3> shL{}, shE{};
  Vec3 eSkyUp;
  std::array<Vec3, 5> eSkyPit;
  bool lamp = false;
  Vec3 lampPos, lampI, spotAxis;
  bool spot = false;
  double cosOuter = 0, cosInner = 1;

  [[nodiscard]] bool inRect(double x, double y) const { return trench && x > x0 && x < x1 && y > y0 && y < y1; }
  [[nodiscard]] bool inPitVolume(const Vec3& p) const {
    return trench && p.z() < 0 && p.z() >= -depth && p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
  }

  // Exit of a ray from inside the pit box [x0, x1] x [y0, y1] x [−depth, 0] (slab method, Kay & Kajiya 1986).
  // `inv` is the componentwise inverse of d (read only where d's component is non-zero).
  [[nodiscard]] PitExit pitExit(const Vec3& p, const Vec3& d, const Vec3& inv) const {
    PitExit e;
    auto take = [&](double t, int face) {
      if (t < e.t) {
        e.t = std::max(t, 0.0);
        e.face = face;
      }
    };
    if (d.x() > 0) take((x1 - p.x()) * inv.x(), 1);
    if (d.x() < 0) take((x0 - p.x()) * inv.x(), 0);
    if (d.y() > 0) take((y1 - p.y()) * inv.y(), 3);
    if (d.y() < 0) take((y0 - p.y()) * inv.y(), 2);
    if (d.z() > 0) take(-p.z() * inv.z(), 5);
    if (d.z() < 0) take((-depth - p.z()) * inv.z(), 4);
    return e;
  }

  // Ray–ellipsoid: |M (o − c) + t M d|² = 1. Returns the entry and exit t (t0 > t1 when missed).
  static std::pair<double, double> ellipsoidSpan(const PStone& s, const Vec3& w, const Vec3& d) {
    const Vec3 ol = s.M * w, dl = s.M * d;
    const double a = dl.squaredNorm(), b = ol.dot(dl), c = ol.squaredNorm() - 1;
    const double disc = b * b - a * c;
    if (disc < 0) return {1, 0};
    const double q = std::sqrt(disc), ia = 1 / a;
    return {(-b - q) * ia, (-b + q) * ia};
  }

  // The nearest surface along a camera ray o + t d (o = the camera centre; d need not be unit: t is in units of |d|).
  // `candidates`: the stones whose image may contain the ray (all of them, or a row's and column's cull).
  [[nodiscard]] Hit trace(const Vec3& d, std::span<const int> candidates) const {
    Hit h;
    const double dd = d.squaredNorm();
    for (const int i : candidates) {
      const PStone& s = stones[static_cast<std::size_t>(i)];
      const double b = s.wCam.dot(d);  // bounding sphere: |w + t d|² = R² has a root only if b² >= |d|² (|w|² − R²)
      if (s.wCam2mR2 > 0 && (b > 0 || b * b < dd * s.wCam2mR2)) continue;
      const auto [t0, t1] = ellipsoidSpan(s, s.wCam, d);
      if (t0 > t1) continue;
      const double t = t0 > 0 ? t0 : t1;
      if (t > 0 && t < h.t) h = {Kind::Stone, t, i};
    }
    if (o.z() > 0) {
      if (d.z() < 0) {
        const double tg = -o.z() / d.z();
        if (tg < h.t) {
          const Vec3 p = o + tg * d;
          if (!inRect(p.x(), p.y())) {
            h = {Kind::Ground, tg, -1};
          } else {
            const PitExit e = pitExit(p, d, d.cwiseInverse());
            if (tg + e.t < h.t) h = {Kind::Pit, tg + e.t, e.face};
          }
        }
      }
    } else if (inPitVolume(o)) {
      const PitExit e = pitExit(o, d, d.cwiseInverse());
      if (e.face != 5 && e.t < h.t) h = {Kind::Pit, e.t, e.face};
    } else if (h.kind == Kind::Sky) {
      h.kind = Kind::Void;  // a camera under the ground sees nothing
    }
    return h;
  }

  // Is the segment p + t d, t ∈ (0, tMax), blocked by a stone, the ground or the pit? (d unit, p off the surface.)
  // `groundSun`: p is a ground point (z = 0 + offset) and d the sun: only the stones whose shadow box holds p count.
  [[nodiscard]] bool occluded(const Vec3& p, const Vec3& d, double tMax, bool groundSun = false) const {
    for (const PStone& s : stones) {
      if (groundSun && (p.x() < s.sx0 || p.x() > s.sx1 || p.y() < s.sy0 || p.y() > s.sy1)) continue;
      const Vec3 w = p - s.c;
      const double b = w.dot(d), c2 = w.squaredNorm() - s.boundR2;
      if (c2 > 0 && (b > 0 || b * b < c2)) continue;
      const auto [t0, t1] = ellipsoidSpan(s, w, d);
      if (t0 <= t1 && t1 > 0 && t0 < tMax) return true;
    }
    if (inPitVolume(p)) {
      const PitExit e = pitExit(p, d, d.cwiseInverse());
      return e.face != 5 && e.t < tMax;  // through the opening, a rising ray meets nothing else
    }
    if (p.z() < 0) return true;  // inside the soil (a buried part of a stone)
    if (d.z() >= 0) return false;
    const double tg = -p.z() / d.z();
    if (tg >= tMax) return false;
    const Vec3 g = p + tg * d;
    if (!inRect(g.x(), g.y())) return true;
    return tg + pitExit(g, d, d.cwiseInverse()).t < tMax;
  }

  // Cosine-weighted view factor of the pit's opening from p with normal n (Lambert's polygon formula; exact for a
  // polygon wholly on the positive side of the tangent plane, which the convex pit guarantees for its own faces).
  [[nodiscard]] double openingViewFactor(const Vec3& p, const Vec3& n) const {
    const std::array<Vec3, 4> v = {Vec3(x0, y0, 0) - p, Vec3(x1, y0, 0) - p, Vec3(x1, y1, 0) - p, Vec3(x0, y1, 0) - p};
    double sum = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec3& a = v[i];
      const Vec3& b = v[(i + 1) % 4];
      const Vec3 c = a.cross(b);
      const double cn = c.norm();
      if (cn < 1e-300) continue;
      sum += std::atan2(cn, a.dot(b)) * n.dot(c) / cn;
    }
    return std::clamp(std::abs(sum) / (2 * kPi), 0.0, 1.0);
  }

  // Cosine-weighted solid angle of the stones (as spheres of their mean radius) seen from a point of the ground or
  // the pit: max(0, n·ŵ)(r/|w|)² each, times the stone's fraction above ground, faded out between 4 r and 8 r.
  [[nodiscard]] double stoneOcclusion(const Vec3& p, const Vec3& n) const {
    double occ = 0;
    for (const PStone& s : stones) {
      const Vec3 w = s.c - p;
      const double d2 = w.squaredNorm();
      if (d2 >= s.fadeEnd2) continue;
      const double wn = n.dot(w);
      if (wn <= 0) continue;
      const double dd2 = std::max(d2, s.reff2), invDist = 1 / std::sqrt(dd2);
      const double fade = d2 <= s.fadeStart2 ? 1.0 : 1.0 - smoothstep(4.0, 8.0, dd2 * invDist / s.reff);
      occ += (wn * invDist) * (s.reff2 * invDist * invDist) * s.aboveFraction * fade;
    }
    return occ;
  }

  [[nodiscard]] Vec3 soilAt(double x, double y) const {
    if (soil == nullptr) return soilAlbedo;
    const double tx = x * invTexel - 0.5, ty = y * invTexel - 0.5;
    const double fxl = std::floor(tx), fyl = std::floor(ty);
    const double ax = tx - fxl, ay = ty - fyl;
    const int mask = soil->size - 1;
    // Wrap in 64-bit so far-away points (and negative ones) stay exact; the size is a power of two.
    const auto ix = static_cast<long long>(fxl), iy = static_cast<long long>(fyl);
    const int i0 = static_cast<int>(ix & mask), i1 = static_cast<int>((ix + 1) & mask);
    const int j0 = static_cast<int>(iy & mask), j1 = static_cast<int>((iy + 1) & mask);
    const std::uint8_t* t = soil->rgba.data();
    const auto at = [&](int i, int j) { return t + (static_cast<std::size_t>(j) * soil->size + i) * 4; };
    const std::uint8_t *p00 = at(i0, j0), *p10 = at(i1, j0), *p01 = at(i0, j1), *p11 = at(i1, j1);
    // Integer bilinear weights in 1/256 of a texel (no byte-to-double conversion per texel).
    const int wx = static_cast<int>(ax * 256), wy = static_cast<int>(ay * 256);
    constexpr double kScale = kSoilAlbedoStep / 65536.0;
    Vec3 a;
    for (int c = 0; c < 3; ++c) {
      const int top = p00[c] * (256 - wx) + p10[c] * wx, bottom = p01[c] * (256 - wx) + p11[c] * wx;
      a[c] = kScale * (top * (256 - wy) + bottom * wy);
    }
    return a;
  }

  // A tag's reflectance at a ground point (later tags cover earlier ones), or −1 when no tag is there.
  [[nodiscard]] double tagAt(double x, double y) const {
    for (auto it = tags.rbegin(); it != tags.rend(); ++it) {
      const PTag& g = *it;
      const double dx = x - g.centre.x(), dy = y - g.centre.y();
      const double xt = g.cosYaw * dx + g.sinYaw * dy, yt = -g.sinYaw * dx + g.cosYaw * dy;  // R_z(−yaw)
      if (std::abs(xt) >= g.half || std::abs(yt) >= g.half) continue;
      // Texture row 0 at y = +half, column 0 at x = −half (tracking::PlanarTarget).
      const int col = std::min(static_cast<int>((xt + g.half) / g.width * g.cells), g.cells - 1);
      const int row = std::min(static_cast<int>((g.half - yt) / g.width * g.cells), g.cells - 1);
      return g.data[static_cast<std::size_t>(row) * g.step + static_cast<std::size_t>(col)] >= 128 ? kTagWhiteAlbedo
                                                                                                   : kTagBlackAlbedo;
    }
    return -1;
  }

  // The albedo of the last card holding the ground point (x, y) into `albedo`; false when no card is there.
  [[nodiscard]] bool cardAt(double x, double y, Vec3& albedo) const {
    for (auto it = cards.rbegin(); it != cards.rend(); ++it) {
      const PCard& c = *it;
      const double dx = x - c.centre.x(), dy = y - c.centre.y();
      const double xc = c.cosYaw * dx + c.sinYaw * dy, yc = -c.sinYaw * dx + c.cosYaw * dy;  // R_z(−yaw)
      if (std::abs(xc) >= c.half || std::abs(yc) >= c.half) continue;
      albedo = c.albedo;
      return true;
    }
    return false;
  }

  // Irradiance from the sun and the lamp with their shadow rays (n unit, p on the surface).
  [[nodiscard]] Vec3 directIrradiance(const Vec3& p, const Vec3& n, bool onGround = false) const {
    Vec3 e = Vec3::Zero();
    const Vec3 q = p + kSurfaceOffset_m * n;
    if (sun) {
      const double c = n.dot(l);
      if (c > 0 && !occluded(q, l, kInf, onGround)) e += c * eSun;
    }
    if (lamp) {
      const Vec3 w = lampPos - q;
      const double d2 = w.squaredNorm();
      if (d2 > 1e-12) {
        const double dist = std::sqrt(d2);
        const Vec3 om = w / dist;
        const double c = n.dot(om);
        double s = 1;
        if (spot) s = smoothstep(cosOuter, cosInner, -om.dot(spotAxis));
        if (c > 0 && s > 0 && !occluded(q, om, dist)) e += (c * s / d2) * lampI;
      }
    }
    return e;
  }

  // Outgoing radiance towards the camera along d (not necessarily unit). `cache`: the pit faces' openness of this pixel
  // so far.
  [[nodiscard]] Vec3 radiance(const Vec3& d, std::span<const int> candidates, PixelCache& cache) const {
    const Hit h = trace(d, candidates);
    switch (h.kind) {
      case Kind::Sky: return shEval(shL, d.normalized()).cwiseMax(0.0);
      case Kind::Void: return Vec3::Zero();
      case Kind::Ground: {
        const Vec3 p = o + h.t * d;
        const Vec3 n(0, 0, 1);
        const double tag = tagAt(p.x(), p.y());
        Vec3 albedo;
        if (tag >= 0)
          albedo = Vec3::Constant(tag);
        else if (!cardAt(p.x(), p.y(), albedo))
          albedo = soilAt(p.x(), p.y());
        if (!cache.groundValid) {
          cache.groundOpenness = stones.empty() ? 1.0 : std::max(0.0, 1.0 - stoneOcclusion(p, n));
          cache.groundValid = true;
        }
        const double openness = cache.groundOpenness;
        return (kInvPi * albedo.array() * (directIrradiance(p, n, true) + openness * eSkyUp).array()).matrix();
      }
      case Kind::Pit: {
        Vec3 p = o + h.t * d;
        const auto face = static_cast<std::size_t>(h.index);
        // Snap onto the face (the slab's t carries round-off) so the shadow ray starts inside the pit.
        Vec3 albedo;
        switch (face) {
          case 0:
            p.x() = x0;
            albedo = soilAt(p.y() + 3.1, p.z() + 1.9);
            break;
          case 1:
            p.x() = x1;
            albedo = soilAt(p.y() + 5.3, p.z() + 0.7);
            break;
          case 2:
            p.y() = y0;
            albedo = soilAt(p.x() + 0.7, p.z() + 3.3);
            break;
          case 3:
            p.y() = y1;
            albedo = soilAt(p.x() + 2.9, p.z() + 4.1);
            break;
          default:
            p.z() = -depth;
            albedo = soilAt(p.x() + 1.37, p.y() + 2.71);
            break;
        }
        const Vec3& n = kPitNormals[face];
        if (!cache.valid[face]) {
          cache.openness[face] = openingViewFactor(p, n);
          if (!stones.empty()) cache.openness[face] = std::max(0.0, cache.openness[face] - stoneOcclusion(p, n));
          cache.valid[face] = true;
        }
        const double openness = cache.openness[face];
        return (kInvPi * pitScale * albedo.array() * (directIrradiance(p, n) + openness * eSkyPit[face]).array())
            .matrix();
      }
      case Kind::Stone: {
        const PStone& s = stones[static_cast<std::size_t>(h.index)];
        const Vec3 p = o + h.t * d;
        const Vec3 n = (s.M.transpose() * (s.M * (p - s.c))).normalized();
        double openness = 1;
        if (inPitVolume(p)) openness = openingViewFactor(p, Vec3(0, 0, 1));
        const Vec3 eSky = shEval(shE, n).cwiseMax(0.0);
        return (kInvPi * s.albedo.array() * (directIrradiance(p, n) + openness * eSky).array()).matrix();
      }
    }
    return Vec3::Zero();
  }

  // Normalised image coordinates of pixel (u, v): K⁻¹, then the distortion inverted by OpenCV's fixed-point
  // iteration (cv::undistortPoints: x ← (x_d − δ(x)) / radial(x)).
  [[nodiscard]] Vec3 cameraRay(double u, double v) const {
    const double yd = (v - cy) * invFy;
    const double xd = (u - cx - skew * yd) * invFx;
    double x = xd, y = yd;
    if (distorted) {
      for (int it = 0; it < 20; ++it) {
        const double r2 = x * x + y * y;
        const double icdist = (1 + ((k[7] * r2 + k[6]) * r2 + k[5]) * r2) / (1 + ((k[4] * r2 + k[1]) * r2 + k[0]) * r2);
        const double dx = 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
        const double dy = k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
        x = (xd - dx) * icdist;
        y = (yd - dy) * icdist;
      }
    }
    return R * Vec3(x, y, 1);  // not normalised: the tracer does not need it, the sky normalises its own rays
  }
};

Status prepareCamera(const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam, Prepared& p) {
  if (Status s = camera.validate(); !s) return makeError("ground render: " + s.error().message);
  if (camera.distortion.size() > 8)
    for (std::size_t i = 8; i < camera.distortion.size(); ++i)
      if (camera.distortion[i] != 0)
        return makeError("ground render: thin-prism/tilt distortion terms (12/14 coefficients) are not supported");
  if (!T_marker_cam.matrix().allFinite()) return makeError("ground render: T_marker_cam is not finite");
  const Mat3 R = T_marker_cam.linear();
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    return makeError("ground render: T_marker_cam's rotation is not a rotation");
  p.fx = camera.fx;
  p.fy = camera.fy;
  p.cx = camera.cx;
  p.cy = camera.cy;
  p.skew = camera.skew;
  p.invFx = 1 / camera.fx;
  p.invFy = 1 / camera.fy;
  for (std::size_t i = 0; i < std::min<std::size_t>(8, camera.distortion.size()); ++i) {
    p.k[i] = camera.distortion[i];
    if (p.k[i] != 0) p.distorted = true;
  }
  p.R = R;
  p.o = T_marker_cam.translation();
  return {};
}

Status prepareScene(const GroundScene& scene, Prepared& p) {
  if (scene.soil != nullptr) {
    const SoilTexture& t = *scene.soil;
    if (t.size <= 0 || (t.size & (t.size - 1)) != 0 || !(t.texel_m > 0) ||
        t.rgba.size() != static_cast<std::size_t>(t.size) * t.size * 4)
      return makeError("ground render: the soil texture is malformed (size a power of two, texel > 0, 4 bytes each)");
    p.soil = scene.soil.get();
    p.invTexel = 1 / t.texel_m;
  }
  if (!finite3(scene.soilAlbedo) || scene.soilAlbedo.minCoeff() < 0)
    return makeError("ground render: soil albedo must be finite and >= 0");
  p.soilAlbedo = scene.soilAlbedo;
  const GroundTrench& tr = scene.trench;
  if (tr.present) {
    if (!std::isfinite(tr.x0) || !std::isfinite(tr.x1) || !std::isfinite(tr.y0) || !std::isfinite(tr.y1) ||
        !(tr.x0 < tr.x1) || !(tr.y0 < tr.y1) || !(tr.depth_m > 0) || !std::isfinite(tr.depth_m) ||
        !(tr.albedoScale >= 0) || !std::isfinite(tr.albedoScale))
      return makeError("ground render: the trench needs x0 < x1, y0 < y1, 0 < depth, finite, albedo scale >= 0");
    p.trench = true;
    p.x0 = tr.x0;
    p.x1 = tr.x1;
    p.y0 = tr.y0;
    p.y1 = tr.y1;
    p.depth = tr.depth_m;
    p.pitScale = tr.albedoScale;
  }
  p.stones.reserve(scene.stones.size());
  for (std::size_t i = 0; i < scene.stones.size(); ++i) {
    const GroundStone& s = scene.stones[i];
    if (!finite3(s.centre) || !finite3(s.radii) || !(s.radii.minCoeff() > 0) || !std::isfinite(s.yaw) ||
        !finite3(s.albedo) || s.albedo.minCoeff() < 0)
      return makeError("ground render: stone " + std::to_string(i) + " needs finite values and radii > 0");
    PStone q;
    q.c = s.centre;
    const Mat3 Rz = Eigen::AngleAxisd(s.yaw, Vec3::UnitZ()).toRotationMatrix();
    q.M = s.radii.cwiseInverse().asDiagonal() * Rz.transpose();
    const double rMax = s.radii.maxCoeff();
    q.boundR2 = rMax * rMax * (1 + 1e-9);
    q.reff = std::cbrt(s.radii.x() * s.radii.y() * s.radii.z());
    q.reff2 = q.reff * q.reff;
    q.fadeStart2 = 16 * q.reff2;
    q.fadeEnd2 = 64 * q.reff2;
    q.aboveFraction = std::clamp((s.centre.z() + s.radii.z()) / (2 * s.radii.z()), 0.0, 1.0);
    q.albedo = s.albedo;
    q.wCam = p.o - q.c;
    q.wCam2mR2 = q.wCam.squaredNorm() - q.boundR2;
    p.stones.push_back(q);
  }
  p.tags.reserve(scene.tags.size());
  for (std::size_t i = 0; i < scene.tags.size(); ++i) {
    const GroundTag& g = scene.tags[i];
    if (g.bitmap.type() != CV_8UC1 || g.bitmap.empty() || g.bitmap.rows != g.bitmap.cols || g.widthAtBorder <= 0 ||
        g.widthAtBorder > g.bitmap.cols || !(g.tagSize_m > 0) || !std::isfinite(g.tagSize_m) || !g.centre.allFinite() ||
        !std::isfinite(g.yaw))
      return makeError("ground render: tag " + std::to_string(i) + " is malformed (make it with makeGroundTag)");
    PTag q;
    q.centre = g.centre;
    q.cosYaw = std::cos(g.yaw);
    q.sinYaw = std::sin(g.yaw);
    q.cells = g.bitmap.cols;
    q.width = g.tagSize_m * q.cells / g.widthAtBorder;
    q.half = 0.5 * q.width;
    q.data = g.bitmap.ptr<std::uint8_t>(0);
    q.step = g.bitmap.step[0];
    p.tags.push_back(q);
  }
  p.cards.reserve(scene.cards.size());
  for (std::size_t i = 0; i < scene.cards.size(); ++i) {
    const GroundCard& c = scene.cards[i];
    if (!c.centre.allFinite() || !(c.size_m > 0) || !std::isfinite(c.size_m) || !std::isfinite(c.yaw) ||
        !finite3(c.albedo) || c.albedo.minCoeff() < 0 || c.albedo.maxCoeff() > 1)
      return makeError("ground render: card " + std::to_string(i) +
                       " needs a finite centre and yaw, a size > 0 and an albedo in [0, 1]");
    PCard q;
    q.centre = c.centre;
    q.cosYaw = std::cos(c.yaw);
    q.sinYaw = std::sin(c.yaw);
    q.half = 0.5 * c.size_m;
    q.albedo = c.albedo;
    p.cards.push_back(q);
  }
  return {};
}

Status prepareLighting(const GroundLighting& L, Prepared& p) {
  if (L.sunVisible) {
    if (!finite3(L.sunDirection) || std::abs(L.sunDirection.norm() - 1) > 1e-6)
      return makeError("ground render: the sun direction must be a unit vector");
    if (!finite3(L.sunIrradiance) || L.sunIrradiance.minCoeff() < 0)
      return makeError("ground render: the sun's irradiance must be finite and >= 0");
    p.sun = true;
    p.l = L.sunDirection;
    p.eSun = L.sunIrradiance;
    for (PStone& s : p.stones) {
      if (!(p.l.z() > 1e-9)) {  // a sun on or below the horizon: no cull
        s.sx0 = s.sy0 = -kInf;
        s.sx1 = s.sy1 = kInf;
        continue;
      }
      const double r = std::sqrt(s.boundR2);
      for (int c = 0; c < 8; ++c) {
        const Vec3 corner = s.c + r * Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
        const Vec3 g = corner - (corner.z() / p.l.z()) * p.l;
        s.sx0 = std::min(s.sx0, g.x() - 1e-3);
        s.sx1 = std::max(s.sx1, g.x() + 1e-3);
        s.sy0 = std::min(s.sy0, g.y() - 1e-3);
        s.sy1 = std::max(s.sy1, g.y() + 1e-3);
      }
    }
  }
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 9; ++i) {
      const double v = L.skyRadiance.channel[k][i];
      if (!std::isfinite(v)) return makeError("ground render: the sky SH is not finite");
      p.shL[k][i] = v;
      // Irradiance: Â_l L_lm (Ramamoorthi & Hanrahan 2001, eq. 8): π, 2π/3, π/4 for bands 0, 1, 2.
      p.shE[k][i] = v * (i == 0 ? kPi : i < 4 ? 2 * kPi / 3 : kPi / 4);
    }
  p.eSkyUp = shEval(p.shE, Vec3(0, 0, 1)).cwiseMax(0.0);
  for (std::size_t f = 0; f < 5; ++f) p.eSkyPit[f] = shEval(p.shE, kPitNormals[f]).cwiseMax(0.0);
  const GroundLamp& lamp = L.lamp;
  if (lamp.present) {
    if (!finite3(lamp.position_m) || !finite3(lamp.intensity) || lamp.intensity.minCoeff() < 0 ||
        !finite3(lamp.spotAxis))
      return makeError("ground render: the lamp needs a finite position and an intensity >= 0");
    p.lamp = true;
    p.lampPos = lamp.position_m;
    p.lampI = lamp.intensity;
    if (lamp.spotAxis.squaredNorm() > 0) {
      if (std::abs(lamp.spotAxis.norm() - 1) > 1e-6) return makeError("ground render: the spot axis must be unit");
      if (!(lamp.spotInner >= 0) || !(lamp.spotInner < lamp.spotOuter) || !(lamp.spotOuter < kPi))
        return makeError("ground render: the spot needs 0 <= inner < outer < π");
      p.spot = true;
      p.spotAxis = lamp.spotAxis;
      p.cosInner = std::cos(lamp.spotInner);
      p.cosOuter = std::cos(lamp.spotOuter);
    }
  }
  return {};
}

}  // namespace

// ---- soil ---------------------------------------------------------------------------------------------------------
std::shared_ptr<const SoilTexture> makeSoilTexture(std::uint64_t seed, int size, double texel_m) {
  if (size < 64 || (size & (size - 1)) != 0) size = 1024;
  if (!(texel_m > 0) || !std::isfinite(texel_m)) texel_m = 0.005;
  auto tex = std::make_shared<SoilTexture>();
  tex->size = size;
  tex->texel_m = texel_m;
  tex->rgba.resize(static_cast<std::size_t>(size) * size * 4);
  // Value noise (Perlin 1985's lattice with smoothstep interpolation) on a lattice of `cell` texels that tiles with
  // the texture (size / cell lattice points each way).
  const auto noise = [&](std::uint64_t octaveSeed, int cell, double x, double y) {
    const int period = std::max(1, size / cell);
    const double gx = x / cell, gy = y / cell;
    const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
    const double fx = gx - ix, fy = gy - iy;
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    const auto lat = [&](int i, int j) {
      const auto a = static_cast<std::uint64_t>(((i % period) + period) % period);
      const auto b = static_cast<std::uint64_t>(((j % period) + period) % period);
      return unitFromHash(hash3(octaveSeed, a, b));
    };
    const double v00 = lat(ix, iy), v10 = lat(ix + 1, iy), v01 = lat(ix, iy + 1), v11 = lat(ix + 1, iy + 1);
    return (1 - sy) * ((1 - sx) * v00 + sx * v10) + sy * ((1 - sx) * v01 + sx * v11);
  };
  constexpr std::array<int, 6> kCells = {64, 32, 16, 8, 4, 2};
  constexpr std::array<double, 6> kAmp = {1.0, 0.55, 0.32, 0.2, 0.15, 0.12};
  double ampSum = 0;
  for (double a : kAmp) ampSum += a;
  // Colour ratios of luminance 1 (Rec.709: 0.2126 R + 0.7152 G + 0.0722 B): reddish and greyish brown.
  const auto normalised = [](Vec3 c) { return Vec3(c / (0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z())); };
  const Vec3 reddish = normalised(Vec3(1.30, 0.95, 0.68)), greyish = normalised(Vec3(1.10, 1.0, 0.86));
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double x = i + 0.5, y = j + 0.5;
      double f = 0;
      for (std::size_t o = 0; o < kCells.size(); ++o) f += kAmp[o] * noise(seed * 16 + o, kCells[o], x, y);
      f /= ampSum;
      const double v = std::clamp(0.5 + 2.2 * (f - 0.5), 0.0, 1.0);  // the sum concentrates near ½: stretch it
      const double hue = 0.65 * noise(seed * 16 + 8, 128, x, y) + 0.35 * noise(seed * 16 + 9, 32, x, y);
      const Vec3 albedo = (0.15 + 0.20 * v) * ((1 - hue) * reddish + hue * greyish);
      std::uint8_t* px = tex->rgba.data() + (static_cast<std::size_t>(j) * size + i) * 4;
      for (int c = 0; c < 3; ++c)
        px[c] = static_cast<std::uint8_t>(std::clamp(std::lround(albedo[c] / kSoilAlbedoStep), 0L, 255L));
      px[3] = 255;
    }
  return tex;
}

// ---- tags ---------------------------------------------------------------------------------------------------------
Result<GroundTag> makeGroundTag(const tracking::TagFamilyInfo& family, int id, double tagSize_m, const Vec2& centre,
                                double yaw) {
  if (!(tagSize_m > 0) || !std::isfinite(tagSize_m))
    return makeError("ground tag: size " + std::to_string(tagSize_m) + " m must be positive");
  if (!centre.allFinite() || !std::isfinite(yaw)) return makeError("ground tag: centre and yaw must be finite");
  Result<cv::Mat> bmp = tracking::tagBitmap(family, id);
  if (!bmp) return makeError("ground tag: " + bmp.error().message);
  GroundTag t;
  t.id = id;
  t.tagSize_m = tagSize_m;
  t.centre = centre;
  t.yaw = yaw;
  t.bitmap = std::move(bmp).value();
  t.widthAtBorder = family.widthAtBorder;
  return t;
}

Iso3 tagPose(const GroundTag& tag) {
  Iso3 T = Iso3::Identity();
  T.linear() = Eigen::AngleAxisd(tag.yaw, Vec3::UnitZ()).toRotationMatrix();
  T.translation() = Vec3(tag.centre.x(), tag.centre.y(), 0);
  return T;
}

std::array<Vec3, 4> tagCornersInMarker(const GroundTag& tag) {
  const double h = 0.5 * tag.tagSize_m;
  const Iso3 T = tagPose(tag);
  // tracking::tagCornerPoints' order: (−h, −h), (h, −h), (h, h), (−h, h).
  return {T * Vec3(-h, -h, 0), T * Vec3(h, -h, 0), T * Vec3(h, h, 0), T * Vec3(-h, h, 0)};
}

// ---- cards --------------------------------------------------------------------------------------------------------
std::array<Vec3, 4> cardCornersInMarker(const GroundCard& card) {
  const double h = 0.5 * card.size_m, c = std::cos(card.yaw), s = std::sin(card.yaw);
  std::array<Vec3, 4> out;
  const std::array<Vec2, 4> local = {Vec2(-h, -h), Vec2(h, -h), Vec2(h, h), Vec2(-h, h)};
  for (std::size_t i = 0; i < 4; ++i)
    out[i] = Vec3(card.centre.x() + c * local[i].x() - s * local[i].y(),
                  card.centre.y() + s * local[i].x() + c * local[i].y(), 0);
  return out;
}

// The two spots (header: defaultSiteScene): on the sun's side of the find that stands on the tag.
constexpr double kCardSize_m = 0.20;

GroundCard defaultRealCard() {
  GroundCard c;
  c.centre = Vec2(0.35, -0.45);
  c.size_m = kCardSize_m;
  return c;
}

GroundCard defaultVirtualCard() {
  GroundCard c;
  c.centre = Vec2(0.75, -0.05);
  c.size_m = kCardSize_m;
  return c;
}

// ---- the default site ---------------------------------------------------------------------------------------------
Result<GroundScene> defaultSiteScene(std::uint64_t seed) {
  GroundScene s;
  s.soil = makeSoilTexture(seed);
  Result<tracking::TagFamilyInfo> fam = tracking::tagFamilyInfo("tag36h11");
  if (!fam) return makeError("default site: " + fam.error().message);
  Result<GroundTag> tag = makeGroundTag(*fam, 0, 0.16, Vec2(0, 0), 0.0);
  if (!tag) return tag.error();
  s.tags.push_back(std::move(tag).value());
  s.trench = {true, -1.0, 1.0, 1.0, 2.5, 0.6, 0.85};
  s.cards.push_back(defaultRealCard());
  const std::array<GroundCard, 2> spots = {defaultRealCard(), defaultVirtualCard()};
  Stream rng(splitmix64(seed ^ 0x5707E5ull));
  const int count = 3 + static_cast<int>(rng.uniform() * 4) % 4;
  for (int attempt = 0; attempt < 1000 && static_cast<int>(s.stones.size()) < count; ++attempt) {
    GroundStone st;
    const double r = rng.uniform(0.04, 0.15);
    st.radii = Vec3(r * rng.uniform(0.85, 1.2), r * rng.uniform(0.7, 1.0), r * rng.uniform(0.5, 0.8));
    st.centre = Vec3(rng.uniform(-1.8, 1.8), rng.uniform(-1.5, 3.2), st.radii.z() * rng.uniform(-0.2, 0.5));
    st.yaw = rng.uniform(0, kPi);
    const double grey = rng.uniform(0.25, 0.5);
    st.albedo = grey * Vec3(rng.uniform(0.97, 1.03), 1.0, rng.uniform(0.94, 1.02));
    const double rMax = st.radii.maxCoeff();
    const Vec2 c = st.centre.head<2>();
    if (c.norm() < 0.35 + rMax) continue;  // clear of the tag (its white border reaches 0.1 m from the centre)
    bool onCard = false;  // clear of both card spots (nor shading them much: 0.1 m beyond the half diagonal)
    for (const GroundCard& k : spots)
      if ((k.centre - c).norm() < k.size_m * std::sqrt(0.5) + 0.10 + rMax) onCard = true;
    if (onCard) continue;
    if (c.x() > s.trench.x0 - rMax - 0.05 && c.x() < s.trench.x1 + rMax + 0.05 && c.y() > s.trench.y0 - rMax - 0.05 &&
        c.y() < s.trench.y1 + rMax + 0.05)
      continue;  // clear of the trench
    bool overlaps = false;
    for (const GroundStone& o : s.stones)
      if ((o.centre.head<2>() - c).norm() < o.radii.maxCoeff() + rMax + 0.05) overlaps = true;
    if (overlaps) continue;
    s.stones.push_back(st);
  }
  return s;
}

// ---- lighting -----------------------------------------------------------------------------------------------------
Result<GroundLighting> skyLighting(const Vec3& sunDirection_marker, double turbidity, double overcastFraction,
                                   double groundAlbedo) {
  if (!finite3(sunDirection_marker) || !(sunDirection_marker.norm() > 0))
    return makeError("sky lighting: the sun direction must be finite and non-zero");
  if (!(overcastFraction >= 0 && overcastFraction <= 1))
    return makeError("sky lighting: overcast fraction " + std::to_string(overcastFraction) + " is outside [0, 1]");
  const Vec3 l = sunDirection_marker.normalized();
  sky::SkyParams pc;
  pc.sunDirection = l;
  pc.turbidity = turbidity;
  pc.condition = sky::SkyCondition::Clear;
  pc.groundAlbedo = groundAlbedo;
  Result<sky::Sky> clear = sky::Sky::create(pc);
  if (!clear) return makeError("sky lighting: " + clear.error().message);
  sky::SkyParams po = pc;
  po.condition = sky::SkyCondition::Overcast;
  Result<sky::Sky> overcast = sky::Sky::create(po);
  if (!overcast) return makeError("sky lighting: " + overcast.error().message);
  const ShRgb a = sh::toShRgb(sky::projectSky(*clear, sky::fullPlan(*clear, 2)).skyRadiance);
  const ShRgb b = sh::toShRgb(sky::projectSky(*overcast, sky::fullPlan(*overcast, 2)).skyRadiance);
  GroundLighting g;
  g.sunDirection = l;
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 9; ++i)
      g.skyRadiance.channel[k][i] = (1 - overcastFraction) * a.channel[k][i] + overcastFraction * b.channel[k][i];
  g.sunIrradiance = (1 - overcastFraction) * clear->sunIlluminance();
  g.sunVisible = clear->sunVisible() && overcastFraction < 1;
  return g;
}

// ---- the light at a ground point, as the renderer computes it -------------------------------------------------
Vec3 skyIrradianceUp(const GroundLighting& lighting) {
  Prepared p;
  if (!prepareLighting(lighting, p)) return Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  return p.eSkyUp;
}

double groundOpenness(const GroundScene& scene, const Vec2& point) {
  Prepared p;
  if (!prepareScene(scene, p) || !point.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  return p.stones.empty() ? 1.0 : std::max(0.0, 1.0 - p.stoneOcclusion(Vec3(point.x(), point.y(), 0), Vec3::UnitZ()));
}

bool sunReachesGround(const GroundScene& scene, const GroundLighting& lighting, const Vec2& point) {
  Prepared p;
  if (!prepareScene(scene, p) || !prepareLighting(lighting, p) || !p.sun || !point.allFinite()) return false;
  const Vec3 n = Vec3::UnitZ();
  return n.dot(p.l) > 0 && !p.occluded(Vec3(point.x(), point.y(), 0) + kSurfaceOffset_m * n, p.l, kInf, true);
}

// ---- rendering ----------------------------------------------------------------------------------------------------
Ray pixelRay(const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam, double u, double v) {
  Prepared p;
  if (!prepareCamera(camera, T_marker_cam, p)) return {T_marker_cam.translation(), Vec3::Zero()};
  return {p.o, p.cameraRay(u, v).normalized()};
}

Status renderGroundRows(const GroundScene& scene, const GroundLighting& lighting,
                        const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam,
                        const GroundRenderSettings& settings, int row0, int row1, cv::Mat& radiance) {
  if (settings.supersample < 1 || settings.supersample > 8)
    return makeError("ground render: supersample " + std::to_string(settings.supersample) + " is outside 1..8");
  Prepared p;
  if (Status s = prepareCamera(camera, T_marker_cam, p); !s) return s;
  if (radiance.type() != CV_32FC3 || radiance.cols != camera.width || radiance.rows != camera.height)
    return makeError("ground render: the output must be CV_32FC3 of " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height));
  if (row0 < 0 || row1 < row0 || row1 > camera.height)
    return makeError("ground render: rows [" + std::to_string(row0) + ", " + std::to_string(row1) +
                     ") are outside the image");
  if (Status s = prepareScene(scene, p); !s) return s;
  if (Status s = prepareLighting(lighting, p); !s) return s;
  const int n = settings.supersample;
  const double inv = 1.0 / n, norm = 1.0 / (n * n);
  // Conservative pixel boxes of the stones' bounding spheres: a pixel only tests the stones whose box holds it (the
  // box of a sphere that reaches behind the camera, or of a distorted lens, is the whole image). Pure geometry of
  // the pixel: the same result in any row split.
  struct Box {
    double u0 = -kInf, u1 = kInf, v0 = -kInf, v1 = kInf;
  };
  std::vector<Box> boxes(p.stones.size());
  const Iso3 T_cam_marker = T_marker_cam.inverse();
  for (std::size_t i = 0; i < p.stones.size(); ++i) {
    const PStone& s = p.stones[i];
    const double r = std::sqrt(s.boundR2);
    Box b{kInf, -kInf, kInf, -kInf};
    bool ok = !p.distorted;
    for (int c = 0; c < 8 && ok; ++c) {
      const Vec3 corner = s.c + r * Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
      const Vec3 q = T_cam_marker * corner;
      if (q.z() < 1e-3) {
        ok = false;
        break;
      }
      const double u = p.fx * q.x() / q.z() + p.skew * q.y() / q.z() + p.cx, v = p.fy * q.y() / q.z() + p.cy;
      b = {std::min(b.u0, u), std::max(b.u1, u), std::min(b.v0, v), std::max(b.v1, v)};
    }
    // The box of the cube's corners holds the sphere's image (the cube holds the sphere; a convex hull's image is
    // the hull of its corners' images under a central projection with every corner in front). One pixel of margin.
    boxes[i] = ok ? Box{b.u0 - 1, b.u1 + 1, b.v0 - 1, b.v1 + 1} : Box{};
  }
  std::vector<int> rowStones, pixelStones;
  rowStones.reserve(p.stones.size());
  pixelStones.reserve(p.stones.size());
  for (int v = row0; v < row1; ++v) {
    auto* out = radiance.ptr<float>(v);
    rowStones.clear();
    for (std::size_t i = 0; i < boxes.size(); ++i)
      if (v + 0.5 >= boxes[i].v0 && v - 0.5 <= boxes[i].v1) rowStones.push_back(static_cast<int>(i));
    for (int u = 0; u < camera.width; ++u) {
      pixelStones.clear();
      for (const int i : rowStones)
        if (u + 0.5 >= boxes[static_cast<std::size_t>(i)].u0 && u - 0.5 <= boxes[static_cast<std::size_t>(i)].u1)
          pixelStones.push_back(i);
      Vec3 acc = Vec3::Zero();
      PixelCache cache;
      for (int sy = 0; sy < n; ++sy)
        for (int sx = 0; sx < n; ++sx) {
          // Sub-cell centres of the pixel [u − ½, u + ½] x [v − ½, v + ½] (stratified), optionally jittered.
          double jx = 0.5, jy = 0.5;
          if (settings.jitter) {
            const std::uint64_t h = hash3(static_cast<std::uint64_t>(v) * 0x10000u + static_cast<std::uint64_t>(u),
                                          static_cast<std::uint64_t>(sy * n + sx), 0x6A17u);
            jx = unitFromHash(h);
            jy = unitFromHash(splitmix64(h));
          }
          const double su = u - 0.5 + (sx + jx) * inv, sv = v - 0.5 + (sy + jy) * inv;
          acc += p.radiance(p.cameraRay(su, sv), pixelStones, cache);
        }
      acc *= norm;
      out[3 * u + 0] = static_cast<float>(acc.z());  // B
      out[3 * u + 1] = static_cast<float>(acc.y());  // G
      out[3 * u + 2] = static_cast<float>(acc.x());  // R
    }
  }
  return {};
}

Result<cv::Mat> renderGround(const GroundScene& scene, const GroundLighting& lighting,
                             const tracking::CameraIntrinsics& camera, const Iso3& T_marker_cam,
                             const GroundRenderSettings& settings) {
  if (Status s = camera.validate(); !s) return makeError("ground render: " + s.error().message);
  cv::Mat out(camera.height, camera.width, CV_32FC3, cv::Scalar::all(0));
  if (Status s = renderGroundRows(scene, lighting, camera, T_marker_cam, settings, 0, camera.height, out); !s)
    return s.error();
  return out;
}

// ---- the sensor ---------------------------------------------------------------------------------------------------
Result<cv::Mat> encodeFrame(const cv::Mat& radiance, const SensorSettings& sensor) {
  if (radiance.type() != CV_32FC3 || radiance.empty())
    return makeError("encode frame: the radiance image must be a non-empty CV_32FC3");
  if (!(sensor.gain >= 0) || !std::isfinite(sensor.gain) || !(sensor.gamma >= 1) || !std::isfinite(sensor.gamma) ||
      !(sensor.readNoise >= 0) || !std::isfinite(sensor.readNoise) || !(sensor.fullWell_e >= 0) ||
      !std::isfinite(sensor.fullWell_e) || !std::isfinite(sensor.motionBlur_px) ||
      !std::isfinite(sensor.motionBlurAngle))
    return makeError("encode frame: gain >= 0, gamma >= 1, noise >= 0 and finite blur are required");
  const cv::Mat linear = sensor.motionBlur_px > 1
                             ? tracking::motionBlur(radiance, sensor.motionBlur_px, sensor.motionBlurAngle)
                             : radiance;
  // pixel = round(255 s^(1/γ)) by thresholds: code k is reached at s >= ((k − ½)/255)^γ (monotone, no pow per pixel).
  std::array<double, 255> threshold{};
  for (std::size_t k = 1; k <= 255; ++k)
    threshold[k - 1] = std::pow((static_cast<double>(k) - 0.5) / 255.0, sensor.gamma);
  // A start for the search: the code at the bottom of each of kCells cells of [0, 1], then up the thresholds (the
  // same code as the full search; 0 or 1 steps but near black, where many codes share a cell).
  constexpr int kCells = 4096;
  std::array<std::uint8_t, kCells + 1> start{};
  for (int c = 0; c <= kCells; ++c)
    start[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(
        std::upper_bound(threshold.begin(), threshold.end(), static_cast<double>(c) / kCells) - threshold.begin());
  const auto encode = [&](double v) -> std::uint8_t {
    if (!(v > 0)) return 0;  // and NaN
    if (v >= 1) return 255;
    std::size_t code = start[static_cast<std::size_t>(v * kCells)];
    while (code < 255 && v >= threshold[code]) ++code;
    return static_cast<std::uint8_t>(code);
  };
  const bool noisy = sensor.readNoise > 0 || sensor.fullWell_e > 0;
  const double read2 = sensor.readNoise * sensor.readNoise;
  const double invWell = sensor.fullWell_e > 0 ? 1.0 / sensor.fullWell_e : 0.0;
  cv::Mat out(linear.rows, linear.cols, CV_8UC3);
  const std::uint64_t seedHash = splitmix64(sensor.noiseSeed ^ 0x5E2503u);
  std::uint64_t pixelHash = 0;
  for (int r = 0; r < linear.rows; ++r) {
    const float* in = linear.ptr<float>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    for (int i = 0; i < linear.cols * 3; ++i) {
      double s = sensor.gain * static_cast<double>(in[i]);
      if (noisy) {
        // One hash of (seed, pixel) gives the pixel's three channels 21 bits each: the same noise whatever the
        // thread split.
        const int ch = i % 3;
        if (ch == 0) {
          const std::uint64_t idx = static_cast<std::uint64_t>(r) * static_cast<std::uint64_t>(linear.cols) +
                                    static_cast<std::uint64_t>(i / 3);
          pixelHash = splitmix64(seedHash ^ idx);
        }
        const double uni = (static_cast<double>((pixelHash >> (21 * ch)) & 0x1FFFFFu) + 0.5) * 0x1.0p-21;
        s += inverseNormalCdf(uni) * std::sqrt(std::max(s, 0.0) * invWell + read2);
      }
      o[i] = encode(s);
    }
  }
  return out;
}

}  // namespace facelight::synth
