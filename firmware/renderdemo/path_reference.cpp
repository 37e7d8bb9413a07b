#include "path_reference.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <thread>

namespace facelight::renderdemo {
namespace {

double threadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// N points of the cosine-weighted hemisphere about +z: the Vogel (golden-angle) disk lifted by Malley's method.
std::vector<Vec3f> cosineFibonacci(int n) {
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  std::vector<Vec3f> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double r2 = (k + 0.5) / n;
    const double r = std::sqrt(r2);
    const double phi = golden * k;
    out.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                     static_cast<float>(std::sqrt(1.0 - r2)));
  }
  return out;
}

/// Tangents t, b with (t, b, n) right-handed orthonormal (Duff et al. 2017, listing 3).
void basis(const Vec3f& n, Vec3f& t, Vec3f& b) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float c = n.x() * n.y() * a;
  t = Vec3f(1.0f + sign * n.x() * n.x() * a, sign * c, -sign * n.x());
  b = Vec3f(c, sign + n.y() * n.y() * a, -n.y());
}

/// Runs body(i) for i in [0, count) on `threads` threads (items claimed one at a time); reports progress on stderr
/// under `label` every tenth; returns the threads' CPU seconds summed.
template <typename Body>
double parallelFor(std::size_t count, int threads, const std::string& label, const char* unit, const Body& body) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::atomic<double> cpu{0.0};
  auto work = [&]() {
    const double c0 = threadCpuSeconds();
    for (std::size_t i = next.fetch_add(1); i < count; i = next.fetch_add(1)) {
      body(i);
      const std::size_t d = done.fetch_add(1) + 1;
      if (!label.empty() && count >= 10 && (d * 10) / count != ((d - 1) * 10) / count)
        std::fprintf(stderr, "%s: %3zu %% (%zu/%zu %s)\n", label.c_str(), (d * 100) / count, d, count, unit);
    }
    const double mine = threadCpuSeconds() - c0;
    double seen = cpu.load();
    while (!cpu.compare_exchange_weak(seen, seen + mine)) {
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  return cpu.load();
}

}  // namespace

Result<std::unique_ptr<PathReference>> PathReference::create(const mesh::Mesh& m, const mesh::TextureImage& texture,
                                                             const PathLight& light, const PathReferenceOptions& o) {
  if (!light.skyRadiance) return makeError("path reference: no sky radiance function");
  if (o.skySamples < 1 || o.threads < 1 || o.albedoSubsamples < 1)
    return makeError("path reference: skySamples, threads and albedoSubsamples must be >= 1");
  if (!texture.empty() && m.uvs.size() != m.vertexCount())
    return makeError("path reference: a texture needs one uv per vertex");
  if (!light.sunDirection.allFinite() || light.sunDirection.norm() < 1e-12)
    return makeError("path reference: the sun direction must be finite and non-zero");
  if (!light.sunIrradiance.allFinite() || light.sunIrradiance.minCoeff() < 0)
    return makeError("path reference: the sun irradiance must be finite and >= 0");
  auto caster = prt::makeRayCaster(m);
  if (!caster) return caster.error();
  std::unique_ptr<PathReference> r(new PathReference());
  r->mesh_ = m;
  r->texture_ = texture;
  r->light_ = light;
  r->light_.sunDirection.normalize();
  r->options_ = o;
  r->caster_ = std::move(*caster);
  r->hemisphere_ = cosineFibonacci(o.skySamples);
  r->offset_ = o.rayOffset * std::max(mesh::bounds(m).radius(), 1e-6f);
  // The ground's sky: the same directions about +z, nothing occludes them (the renderer's catcher ignores that).
  Vec3 e = Vec3::Zero();
  for (const Vec3f& d : r->hemisphere_) e += light.skyRadiance(d.cast<double>()).cwiseMax(0.0);
  r->groundSkyY_ = tonemap::luminance(e * (kPi / static_cast<double>(r->hemisphere_.size())));
  return r;
}

Vec3 PathReference::skyIntegral(const Vec3f& origin, const Vec3f& normal) const {
  Vec3f t, b;
  basis(normal, t, b);
  Vec3 acc = Vec3::Zero();
  for (const Vec3f& h : hemisphere_) {
    const Vec3f d = (h.x() * t + h.y() * b + h.z() * normal).normalized();
    if (caster_->occluded(prt::Ray{origin, d})) continue;
    acc += light_.skyRadiance(d.cast<double>()).cwiseMax(0.0);
  }
  return acc * (kPi / static_cast<double>(hemisphere_.size()));
}

Vec3f PathReference::albedoAt(std::uint32_t triangle, float u, float v) const {
  const std::uint32_t* idx = &mesh_.indices[3 * static_cast<std::size_t>(triangle)];
  const float w = 1.0f - u - v;
  if (!texture_.empty()) {
    const mesh::Vec2f uv = w * mesh_.uvs[idx[0]] + u * mesh_.uvs[idx[1]] + v * mesh_.uvs[idx[2]];
    return mesh::sampleLinear(texture_, uv, options_.textureRepeat);
  }
  if (!mesh_.colours.empty()) return w * mesh_.colours[idx[0]] + u * mesh_.colours[idx[1]] + v * mesh_.colours[idx[2]];
  return mesh_.albedo;
}

std::optional<prt::Hit> PathReference::primaryHit(const Vec3f& o, const Vec3f& d) const {
  float tNear = 0;
  for (int guard = 0; guard < 64; ++guard) {
    auto h = caster_->intersect(prt::Ray{o, d, tNear});
    if (!h || h->frontFace) return h;
    tNear = h->t * (1.0f + 1e-6f) + 1e-7f;
  }
  return std::nullopt;
}

Status PathReference::checkVertexSky(std::span<const Vec3f> vertexSky) const {
  if (!vertexSky.empty() && vertexSky.size() != mesh_.vertexCount())
    return makeError("path reference: " + std::to_string(vertexSky.size()) + " vertex sky values for " +
                     std::to_string(mesh_.vertexCount()) + " vertices");
  return {};
}

Result<PixelSample> PathReference::trace(const Vec3& origin, const Vec3& direction,
                                         std::span<const Vec3f> vertexSky) const {
  if (!origin.allFinite() || !direction.allFinite() || direction.norm() < 1e-12)
    return makeError("path reference: a ray needs a finite origin and a finite, non-zero direction");
  if (Status st = checkVertexSky(vertexSky); !st) return st.error();
  return sample(origin.cast<float>(), direction.normalized().cast<float>(), vertexSky);
}

PixelSample PathReference::sample(const Vec3f& o, const Vec3f& d, std::span<const Vec3f> vertexSky) const {
  PixelSample s;
  const std::optional<prt::Hit> hit = primaryHit(o, d);
  const Vec3f sun = light_.sunDirection.cast<float>();
  const bool sunOn = light_.sunIrradiance.maxCoeff() > 0;
  // The ground plane z = 0, in front of the object hit.
  if (options_.ground && d.z() < 0) {
    const float tg = -o.z() / d.z();
    const Vec3f g = o + tg * d;
    const double e = options_.groundExtent_m;
    if (tg > 0 && (!hit || tg < hit->t) && std::fabs(g.x()) <= e && std::fabs(g.y()) <= e) {
      s.kind = PixelKind::Ground;
      const double sunCosY = sunOn ? tonemap::luminance(light_.sunIrradiance) * std::max(0.0f, sun.z()) : 0.0;
      s.sunVisibility = caster_->occluded(prt::Ray{g + offset_ * Vec3f::UnitZ(), sun}) ? 0.0 : 1.0;
      const double total = sunCosY + groundSkyY_;
      s.groundRatio = total > 0 ? (sunCosY * s.sunVisibility + groundSkyY_) / total : 1.0;
      return s;
    }
  }
  if (!hit) return s;
  s.kind = PixelKind::Object;
  const std::uint32_t* idx = &mesh_.indices[3 * static_cast<std::size_t>(hit->triangle)];
  const float u = hit->u, v = hit->v, w = 1.0f - hit->u - hit->v;
  const Vec3f& a = mesh_.positions[idx[0]];
  const Vec3f p = o + hit->t * d;
  Vec3f ng = (mesh_.positions[idx[1]] - a).cross(mesh_.positions[idx[2]] - a).normalized();
  if (ng.dot(d) > 0) ng = -ng;  // the side the ray came from
  Vec3f n = (w * mesh_.normals[idx[0]] + u * mesh_.normals[idx[1]] + v * mesh_.normals[idx[2]]).normalized();
  if (!n.allFinite()) n = ng;
  const Vec3f origin2 = p + offset_ * ng;
  if (vertexSky.empty()) {
    s.skyIrradiance = skyIntegral(origin2, n);
  } else {
    s.skyIrradiance = (w * vertexSky[idx[0]] + u * vertexSky[idx[1]] + v * vertexSky[idx[2]]).cast<double>();
  }
  s.irradiance = s.skyIrradiance;
  const float ndl = n.dot(sun);
  s.sunVisibility = 0;
  if (sunOn && ndl > 0) {
    s.sunVisibility = caster_->occluded(prt::Ray{origin2, sun}) ? 0.0 : 1.0;
    s.irradiance += light_.sunIrradiance * (static_cast<double>(ndl) * s.sunVisibility);
  }
  s.albedo = albedoAt(hit->triangle, u, v).cast<double>();
  s.radiance = s.albedo.cwiseProduct(s.irradiance) / kPi;
  return s;
}

Result<TracedImage> PathReference::image(const gl::Camera& camera, std::span<const Vec3f> vertexSky) const {
  if (camera.width < 1 || camera.height < 1 || !std::isfinite(camera.fx) || !std::isfinite(camera.fy) ||
      camera.fx <= 0 || camera.fy <= 0)
    return makeError("path reference: the camera needs a size and finite, positive focal lengths");
  if (Status st = checkVertexSky(vertexSky); !st) return st.error();
  TracedImage img;
  img.width = camera.width;
  img.height = camera.height;
  img.pixels.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
  const Iso3 T_world_camera = camera.T_camera_world.inverse();
  const Vec3 eye = T_world_camera.translation();
  const Mat3 R = T_world_camera.linear();
  const int k = options_.albedoSubsamples;
  auto ray = [&](double col, double row) {
    return Vec3(R * Vec3((col - camera.cx) / camera.fx, (row - camera.cy) / camera.fy, 1.0)).normalized();
  };
  auto pixel = [&](std::size_t row) {
    const auto y = static_cast<double>(row);
    for (int col = 0; col < img.width; ++col) {
      PixelSample s = sample(eye.cast<float>(), ray(col, y).cast<float>(), vertexSky);
      if (s.kind == PixelKind::Object && k > 1) {
        Vec3 sum = Vec3::Zero();
        int hits = 0;
        for (int j = 0; j < k; ++j) {
          for (int i = 0; i < k; ++i) {
            const Vec3 d = ray(col - 0.5 + (i + 0.5) / k, y - 0.5 + (j + 0.5) / k);
            const auto h = primaryHit(eye.cast<float>(), d.cast<float>());
            if (!h) continue;
            sum += albedoAt(h->triangle, h->u, h->v).cast<double>();
            ++hits;
          }
        }
        if (hits > 0) {
          s.albedo = sum / hits;
          s.radiance = s.albedo.cwiseProduct(s.irradiance) / kPi;
        }
      }
      img.pixels[row * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(col)] = s;
    }
  };
  img.cpuSeconds = parallelFor(static_cast<std::size_t>(img.height), options_.threads, options_.label, "rows", pixel);
  return img;
}

std::vector<Vec3f> PathReference::vertexSkyIrradiance() const {
  std::vector<Vec3f> out(mesh_.vertexCount(), Vec3f::Zero());
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (out.size() + kChunk - 1) / kChunk;
  parallelFor(chunks, options_.threads, options_.label, "vertex chunks", [&](std::size_t c) {
    const std::size_t last = std::min(out.size(), (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < last; ++i)
      out[i] = skyIntegral(mesh_.positions[i] + offset_ * mesh_.normals[i], mesh_.normals[i]).cast<float>();
  });
  return out;
}

cv::Mat toPicture(const TracedImage& img, const tonemap::ReinhardUniforms& tone, const Vec3& backgroundSrgb) {
  cv::Mat out(img.height, img.width, CV_8UC3);
  auto unorm = [](double c) { return static_cast<unsigned char>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0)); };
  const cv::Vec3b bg(unorm(backgroundSrgb.x()), unorm(backgroundSrgb.y()), unorm(backgroundSrgb.z()));
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const PixelSample& s =
          img.pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x)];
      cv::Vec3b& px = out.at<cv::Vec3b>(y, x);
      if (s.kind == PixelKind::Object) {
        const Vec3f c = tonemap::applyPixel(s.radiance.cast<float>(), tone);
        px = cv::Vec3b(unorm(c.x()), unorm(c.y()), unorm(c.z()));
      } else if (s.kind == PixelKind::Ground) {
        const double f = std::pow(std::clamp(s.groundRatio, 0.0, 1.0), 1.0 / 2.2);
        for (int c = 0; c < 3; ++c) px[c] = unorm(bg[c] / 255.0 * f);
      } else {
        px = bg;
      }
    }
  }
  return out;
}

}  // namespace facelight::renderdemo
