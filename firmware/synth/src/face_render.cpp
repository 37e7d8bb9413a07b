#include "facelight/synth/face_render.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>

#include "facelight/light/shading_estimator.hpp"

namespace facelight::synth {
namespace {

// Clamped-cosine convolution per band (Ramamoorthi & Hanrahan 2001): A_0 = π, A_1 = 2π/3, A_2 = π/4.
constexpr double kA[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Fills the normal, albedo and depth of every unmeasured pixel: breadth-first from the measured ones (each new pixel
// the mean of its already-known 4-neighbours), then Jacobi smoothing of the filled pixels only.
TrueFace fillHoles(TrueFace f, const TrueFaceSettings& s) {
  const int w = f.width, h = f.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<double> alb;
  for (std::size_t i = 0; i < n; ++i)
    if (f.valid[i]) alb.push_back(f.albedo[i]);
  const float hole = static_cast<float>(s.holeAlbedo * median(alb));
  std::vector<std::uint8_t> known(f.valid);
  std::deque<std::size_t> queue;
  auto neighbours = [&](std::size_t i, auto&& fn) {
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    if (x > 0) fn(i - 1);
    if (x + 1 < w) fn(i + 1);
    if (y > 0) fn(i - w);
    if (y + 1 < h) fn(i + w);
  };
  for (std::size_t i = 0; i < n; ++i)
    if (known[i]) neighbours(i, [&](std::size_t j) { queue.push_back(j); });
  bool any = std::any_of(known.begin(), known.end(), [](std::uint8_t k) { return k != 0; });
  if (!any) {  // nothing measured: a flat wall facing the camera
    std::fill(f.normal.begin(), f.normal.end(), Vec3f(0, 0, -1));
    std::fill(f.albedo.begin(), f.albedo.end(), 1.f);
    std::fill(f.depth.begin(), f.depth.end(), 0.f);
    return f;
  }
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    if (known[i]) continue;
    Vec3f nsum = Vec3f::Zero();
    float dmax = -std::numeric_limits<float>::infinity();
    int cnt = 0;
    neighbours(i, [&](std::size_t j) {
      if (known[j]) nsum += f.normal[j], dmax = std::max(dmax, f.depth[j]), ++cnt;
    });
    if (cnt == 0) continue;
    f.normal[i] = nsum.norm() > 1e-6f ? Vec3f(nsum.normalized()) : Vec3f(0, 0, -1);
    // The deepest neighbour: a filled shelf never stands in front of the measured rim it continues (a mean would
    // copy the steep rim's nearer pixels outwards and cast false grazing shadows on it).
    f.depth[i] = dmax;
    f.albedo[i] = hole;
    known[i] = 1;
    neighbours(i, [&](std::size_t j) {
      if (!known[j]) queue.push_back(j);
    });
  }
  for (int it = 0; it < s.smoothIterations; ++it) {
    std::vector<Vec3f> nn = f.normal;
    for (std::size_t i = 0; i < n; ++i) {
      if (f.valid[i]) continue;
      Vec3f nsum = Vec3f::Zero();
      neighbours(i, [&](std::size_t j) { nsum += f.normal[j]; });
      if (nsum.norm() > 1e-6f) nn[i] = nsum.normalized();
    }
    f.normal.swap(nn);
  }
  return f;
}

// Bilinear depth at a sub-pixel position (clamped to the grid).
double depthAt(const TrueFace& f, double x, double y) {
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, f.width - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, f.height - 2);
  const double fx = std::clamp(x - x0, 0.0, 1.0), fy = std::clamp(y - y0, 0.0, 1.0);
  const std::size_t i = f.index(x0, y0);
  const std::size_t w = static_cast<std::size_t>(f.width);
  return (1 - fy) * ((1 - fx) * f.depth[i] + fx * f.depth[i + 1]) +
         fy * ((1 - fx) * f.depth[i + w] + fx * f.depth[i + w + 1]);
}

// Bilinear sample of a float image (NaN where not covered; the covered neighbours are re-weighted).
double sampleBilinear(const std::vector<double>& img, int w, int h, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  double sum = 0, wsum = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int xi = x0 + dx, yi = y0 + dy;
      if (xi < 0 || yi < 0 || xi >= w || yi >= h) continue;
      const double v = img[static_cast<std::size_t>(yi) * w + xi];
      if (!std::isfinite(v)) continue;
      const double wt = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      sum += wt * v;
      wsum += wt;
    }
  return wsum > 1e-9 ? sum / wsum : std::numeric_limits<double>::quiet_NaN();
}

std::uint8_t encode(double linear, double gamma) {
  double v = std::max(0.0, linear);
  if (gamma != 1.0) v = 255.0 * std::pow(std::min(1.0, v / 255.0), 1.0 / gamma);
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

}  // namespace

TrueFace trueFaceFromSurface(const light::SubjectSurface& s, const TrueFaceSettings& settings) {
  TrueFace f;
  f.width = s.width;
  f.height = s.height;
  f.normal = s.normal;
  f.albedo = s.albedo;
  f.valid = s.valid;
  for (std::size_t i = 0; i < f.valid.size(); ++i)
    if (f.valid[i] && !(f.normal[i].norm() > 0.5f && f.albedo[i] > 0)) f.valid[i] = 0;
  f.depth = light::integrateNormals(f.width, f.height, f.normal, f.valid, settings.maxGradient);
  return fillHoles(std::move(f), settings);
}

TrueFace trueFaceFromModel(const light::FaceModel& m, const TrueFaceSettings& settings) {
  TrueFace f;
  f.width = m.width;
  f.height = m.height;
  f.normal = m.normal;
  f.albedo = m.albedo;
  f.depth = m.depth;
  f.valid = m.valid;
  return fillHoles(std::move(f), settings);
}

double shIrradiance(const Sh9& radiance, const Vec3& n) {
  double b[9];
  light::shBasisUpTo2(n, 2, b);
  double e = 0;
  for (int j = 0; j < 9; ++j) e += kA[j] * radiance[static_cast<std::size_t>(j)] * b[j];
  return e;
}

Sh9 projectRadiance(const std::function<double(const Vec3&)>& radiance, int samples) {
  Sh9 out{};
  const double w = 4 * kPi / samples;
  for (const Vec3& d : light::fibonacciSphere(samples)) {
    double b[9];
    light::shBasisUpTo2(d, 2, b);
    const double v = radiance(d);
    for (int j = 0; j < 9; ++j) out[static_cast<std::size_t>(j)] += w * v * b[j];
  }
  return out;
}

Vec3 lightVector(const Lighting& lighting) {
  // ∫ Y_1m(ω) ω dω = (4π/3)·c·e_m with c = sqrt(3/4π) and Y_1,−1 = −c y, Y_1,0 = c z, Y_1,1 = −c x (conventions.hpp).
  const double c = std::sqrt(3.0 / (4 * kPi)), k = 4 * kPi / 3 * c;
  const auto& L = lighting.ambient;
  Vec3 v = k * Vec3(-L[3], -L[1], L[2]);
  for (const auto& l : lighting.lights) v += l.intensity * l.direction.normalized();
  return v;
}

namespace {
// zmin: the nearest depth on the map; once the ray is in front of it nothing can block it.
bool visibleImpl(const TrueFace& f, int x, int y, const Vec3& l, double bias, double zmin) {
  const double rho = std::hypot(l.x(), l.y());
  if (rho < 1e-9) return l.z() < 0;  // a light straight at or away from the camera: a height field never blocks it
  const double dx = l.x() / rho, dy = l.y() / rho, dz = l.z() / rho;  // per pixel of image-plane travel
  const double z0 = f.depth[f.index(x, y)];
  for (double t = 0.5;; t += 0.5) {
    const double qx = x + dx * t, qy = y + dy * t;
    if (qx < 0 || qy < 0 || qx > f.width - 1 || qy > f.height - 1) return true;
    const double zr = z0 + dz * t;
    if (zr < zmin - bias) return true;
    if (zr > depthAt(f, qx, qy) + bias) return false;  // the ray passes behind the surface: blocked
  }
}
}  // namespace

bool visibleFrom(const TrueFace& f, int x, int y, const Vec3& l, double bias) {
  return visibleImpl(f, x, y, l, bias, *std::min_element(f.depth.begin(), f.depth.end()));
}

std::vector<double> shadeLinear(const TrueFace& f, const Lighting& lighting, const Quat& R_cam_head, bool castShadows) {
  const Mat3 R = R_cam_head.normalized().toRotationMatrix();
  std::vector<Vec3> lHead;
  for (const auto& l : lighting.lights) lHead.push_back(R.transpose() * l.direction.normalized());
  std::vector<double> out(f.normal.size(), 0.0);
  const double zmin = f.depth.empty() ? 0.0 : *std::min_element(f.depth.begin(), f.depth.end());
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const std::size_t i = f.index(x, y);
      const Vec3 nh = f.normal[i].cast<double>();
      double e = shIrradiance(lighting.ambient, R * nh);
      for (std::size_t k = 0; k < lHead.size(); ++k) {
        const double d = nh.dot(lHead[k]);  // n·l is the same in either frame
        if (d <= 0) continue;
        if (castShadows && !visibleImpl(f, x, y, lHead[k], 0.3, zmin)) continue;
        e += lighting.lights[k].intensity * d;
      }
      out[i] = f.albedo[i] * std::max(0.0, e);
    }
  return out;
}

double exposureFor(const TrueFace& f, const std::vector<double>& linear, double quantile, double level) {
  std::vector<double> v;
  for (std::size_t i = 0; i < linear.size(); ++i)
    if (f.valid[i]) v.push_back(linear[i]);
  if (v.empty()) return 1;
  const auto k = static_cast<std::size_t>(std::clamp(quantile, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k] > 1e-12 ? level / v[k] : 1.0;
}

ViewTransform viewTransform(const TrueFace& f, const Quat& R_cam_head) {
  // Rotation about the measured face's centroid, orthographic projection (x, y of the rotated point).
  ViewTransform t;
  t.R = R_cam_head.normalized().toRotationMatrix();
  double cnt = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x)
      if (f.valid[f.index(x, y)]) t.c += Vec3(x, y, f.depth[f.index(x, y)]), cnt += 1;
  if (cnt > 0) t.c /= cnt;
  return t;
}

namespace {
// z-buffered rasterisation of the height field turned by R_cam_head (two triangles per pixel quad): for each view
// pixel, the crop-frame position of the surface it sees, (−1, −1) where it sees none.
std::vector<Vec2> viewSources(const TrueFace& f, const Quat& R_cam_head) {
  const int w = f.width, h = f.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const ViewTransform vt = viewTransform(f, R_cam_head);
  auto toView = [&](int x, int y) { return vt.apply(Vec3(x, y, f.depth[f.index(x, y)])); };
  // z-buffered rasterisation of the height field (two triangles per pixel quad), keeping the source position.
  std::vector<double> zbuf(n, std::numeric_limits<double>::infinity());
  std::vector<Vec2> src(n, Vec2(-1, -1));
  auto raster = [&](const Vec3(&v)[3], const Vec2(&uv)[3]) {
    const double minx = std::min({v[0].x(), v[1].x(), v[2].x()}), maxx = std::max({v[0].x(), v[1].x(), v[2].x()});
    const double miny = std::min({v[0].y(), v[1].y(), v[2].y()}), maxy = std::max({v[0].y(), v[1].y(), v[2].y()});
    const double area = (v[1].x() - v[0].x()) * (v[2].y() - v[0].y()) - (v[2].x() - v[0].x()) * (v[1].y() - v[0].y());
    if (std::abs(area) < 1e-12) return;
    for (int py = std::max(0, static_cast<int>(std::ceil(miny))); py <= std::min(h - 1, static_cast<int>(maxy)); ++py)
      for (int px = std::max(0, static_cast<int>(std::ceil(minx))); px <= std::min(w - 1, static_cast<int>(maxx));
           ++px) {
        const double b1 = ((px - v[0].x()) * (v[2].y() - v[0].y()) - (v[2].x() - v[0].x()) * (py - v[0].y())) / area;
        const double b2 = ((v[1].x() - v[0].x()) * (py - v[0].y()) - (px - v[0].x()) * (v[1].y() - v[0].y())) / area;
        const double b0 = 1 - b1 - b2;
        if (b0 < -1e-9 || b1 < -1e-9 || b2 < -1e-9) continue;
        const double z = b0 * v[0].z() + b1 * v[1].z() + b2 * v[2].z();
        const std::size_t j = static_cast<std::size_t>(py) * w + px;
        if (z >= zbuf[j]) continue;
        zbuf[j] = z;
        src[j] = b0 * uv[0] + b1 * uv[1] + b2 * uv[2];
      }
  };
  for (int y = 0; y + 1 < h; ++y)
    for (int x = 0; x + 1 < w; ++x) {
      const Vec3 a = toView(x, y), b = toView(x + 1, y), cc = toView(x, y + 1), d = toView(x + 1, y + 1);
      const Vec2 ua(x, y), ub(x + 1, y), uc(x, y + 1), ud(x + 1, y + 1);
      raster({a, b, cc}, {ua, ub, uc});
      raster({b, d, cc}, {ub, ud, uc});
    }
  return src;
}
}  // namespace

std::vector<double> viewLinear(const TrueFace& f, const std::vector<double>& linear, const Quat& R_cam_head) {
  const std::vector<Vec2> src = viewSources(f, R_cam_head);
  std::vector<double> view(src.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t j = 0; j < src.size(); ++j)
    if (src[j].x() >= 0) view[j] = sampleBilinear(linear, f.width, f.height, src[j].x(), src[j].y());
  return view;
}

std::vector<std::uint8_t> renderFromLinear(const TrueFace& f, const std::vector<double>& linear,
                                           const RenderSettings& s) {
  const int w = f.width, h = f.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto sensor = [&](double v) {
    v *= s.exposure;
    const double var = s.readNoise * s.readNoise + s.shotGain * std::max(0.0, v);
    return var > 0 ? v + std::sqrt(var) * gauss(rng) : v;
  };
  std::vector<std::uint8_t> out(n, 0);
  const bool rotated = !s.R_cam_head.normalized().isApprox(Quat::Identity(), 1e-12);
  if (!rotated) {
    for (std::size_t i = 0; i < n; ++i) out[i] = encode(sensor(linear[i]), s.gamma);
    return out;
  }
  const ViewTransform vt = viewTransform(f, s.R_cam_head);
  auto toView = [&](int x, int y) { return vt.apply(Vec3(x, y, f.depth[f.index(x, y)])); };
  const std::vector<Vec2> src = viewSources(f, s.R_cam_head);
  // The camera view: the linear image at the visible surface point, then the sensor.
  std::vector<double> view(n, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t j = 0; j < n; ++j) {
    if (src[j].x() < 0) continue;  // nothing of the face there: black background
    const double v = sampleBilinear(linear, w, h, src[j].x(), src[j].y());
    view[j] = encode(sensor(std::isfinite(v) ? v : 0.0), s.gamma);
  }
  if (!s.frontalise) {
    for (std::size_t j = 0; j < n; ++j)
      out[j] = std::isfinite(view[j]) ? static_cast<std::uint8_t>(std::clamp(std::lround(view[j]), 0L, 255L)) : 0;
    return out;
  }
  // The crop-frame image: each crop pixel's rotated position sampled in the view (background 0).
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3 p = toView(x, y);
      const double v = sampleBilinear(view, w, h, p.x(), p.y());
      out[f.index(x, y)] = std::isfinite(v) ? static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)) : 0;
    }
  return out;
}

std::vector<std::uint8_t> renderImage(const TrueFace& f, const Lighting& lighting, const RenderSettings& s) {
  return renderFromLinear(f, shadeLinear(f, lighting, s.R_cam_head, s.castShadows), s);
}

}  // namespace facelight::synth
