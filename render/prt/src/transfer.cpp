#include "facelight/render/transfer.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "facelight/render/sh.hpp"

namespace facelight::prt {

std::string_view toString(TransferKind k) {
  switch (k) {
    case TransferKind::Unshadowed: return "unshadowed";
    case TransferKind::Shadowed: return "shadowed";
    case TransferKind::Interreflected: return "interreflected";
  }
  return "unknown";
}

Result<TransferKind> transferKindFromString(std::string_view s) {
  for (auto k : {TransferKind::Unshadowed, TransferKind::Shadowed, TransferKind::Interreflected}) {
    if (s == toString(k)) return k;
  }
  return makeError("transfer kind '" + std::string(s) + "': expected unshadowed, shadowed or interreflected");
}

Status validate(const BakeSettings& s) {
  if (s.maxBand < 0 || s.maxBand > kMaxTransferBand)
    return makeError("bake settings: maxBand " + std::to_string(s.maxBand) + " outside [0, " +
                     std::to_string(kMaxTransferBand) + "]");
  if (s.samples < 4) return makeError("bake settings: samples " + std::to_string(s.samples) + " < 4");
  if (s.kind == TransferKind::Interreflected && s.bounces < 1)
    return makeError("bake settings: interreflected transfer needs bounces >= 1, got " + std::to_string(s.bounces));
  if (!std::isfinite(s.rayOffset) || s.rayOffset < 0)
    return makeError("bake settings: rayOffset " + std::to_string(s.rayOffset) + " must be finite and >= 0");
  for (std::size_t i = 0; i < s.vertexAlbedo.size(); ++i) {
    if (!(s.vertexAlbedo[i].minCoeff() >= 0.0f && s.vertexAlbedo[i].maxCoeff() <= 1.0f))
      return makeError("bake settings: vertex albedo " + std::to_string(i) + " outside [0, 1]");
  }
  return {};
}

namespace {
/// 53-bit uniform double in [0, 1) from a 64-bit Mersenne Twister: the same on every standard library.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

SphereSamples::SphereSamples(int samples, int maxBand, std::uint64_t seed)
    : maxBand_(maxBand), count_(shCount(maxBand)) {
  const int side = std::max(1, static_cast<int>(std::floor(std::sqrt(static_cast<double>(samples)))));
  std::mt19937_64 rng(seed);
  directions_.reserve(static_cast<std::size_t>(side) * static_cast<std::size_t>(side));
  basis_.resize(static_cast<std::size_t>(side) * static_cast<std::size_t>(side) * static_cast<std::size_t>(count_));
  std::vector<double> y(static_cast<std::size_t>(count_));
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      // Uniform on the sphere: z uniform in [−1, 1], φ uniform (Archimedes), one jittered point per stratum.
      const double z = 1.0 - 2.0 * (i + uniform01(rng)) / side;
      const double phi = 2.0 * kPi * (j + uniform01(rng)) / side;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Vec3 d(r * std::cos(phi), r * std::sin(phi), z);
      sh::evalBasis(d, maxBand, y);
      std::copy(y.begin(), y.end(), basis_.begin() + static_cast<std::ptrdiff_t>(directions_.size() * y.size()));
      directions_.push_back(d.cast<float>());
    }
  }
}

TransferBaker::TransferBaker(const mesh::Mesh& m, const BakeSettings& s, std::unique_ptr<RayCaster> caster)
    : mesh_(m),
      settings_(s),
      caster_(std::move(caster)),
      samples_(s.samples, s.maxBand, s.seed),
      offset_(s.rayOffset * std::max(mesh::bounds(m).radius(), 1e-6f)) {
  const std::size_t n = m.vertexCount() * static_cast<std::size_t>(shCount(s.maxBand));
  direct_.assign(n, 0.0f);
  if (s.kind == TransferKind::Interreflected) {
    prev_.assign(3 * n, 0.0f);
    next_.assign(3 * n, 0.0f);
    if (s.excludeReceiverAlbedo) excluded_.assign(3 * n, 0.0f);
  }
}

float TransferBaker::albedoAt(std::size_t v, std::size_t ch) const {
  const int c = static_cast<int>(ch);
  if (!settings_.vertexAlbedo.empty()) return settings_.vertexAlbedo[v][c];
  if (!mesh_.colours.empty()) return mesh_.colours[v][c];
  return mesh_.albedo[c];
}

Result<std::unique_ptr<TransferBaker>> TransferBaker::create(const mesh::Mesh& m, const BakeSettings& s,
                                                             RayBackend backend) {
  if (Status st = validate(s); !st) return st.error();
  if (Status st = mesh::validate(m); !st) return makeError("transfer bake: " + st.error().message);
  if (!s.vertexAlbedo.empty() && s.vertexAlbedo.size() != m.vertexCount())
    return makeError("transfer bake: " + std::to_string(s.vertexAlbedo.size()) + " vertex albedos for " +
                     std::to_string(m.vertexCount()) + " vertices");
  std::unique_ptr<RayCaster> caster;
  if (s.kind != TransferKind::Unshadowed) {
    auto c = makeRayCaster(m, backend);
    if (!c) return c.error();
    caster = std::move(c.value());
  }
  return std::unique_ptr<TransferBaker>(new TransferBaker(m, s, std::move(caster)));
}

int TransferBaker::passes() const { return settings_.kind == TransferKind::Interreflected ? 1 + settings_.bounces : 1; }

std::uint64_t TransferBaker::run(int pass, std::size_t first, std::size_t last) {
  last = std::min(last, mesh_.vertexCount());
  return pass == 0 ? runDirect(first, last) : runBounce(first, last);
}

std::uint64_t TransferBaker::runDirect(std::size_t first, std::size_t last) {
  const auto nc = static_cast<std::size_t>(shCount(settings_.maxBand));
  const bool shadowed = settings_.kind != TransferKind::Unshadowed;
  std::vector<double> acc(nc);
  std::uint64_t rays = 0;
  // (1/π) · (4π/N) = 4/N: the estimator weight with the diffuse 1/π folded in (thesis eq. 4.4, 4.5).
  const double w = 4.0 / static_cast<double>(samples_.size());
  for (std::size_t v = first; v < last; ++v) {
    const Vec3f& n = mesh_.normals[v];
    const Vec3f origin = mesh_.positions[v] + offset_ * n;
    std::fill(acc.begin(), acc.end(), 0.0);
    for (std::size_t s = 0; s < samples_.size(); ++s) {
      const Vec3f& d = samples_.direction(s);
      const float c = n.dot(d);
      if (c <= 0.0f) continue;
      if (shadowed) {
        ++rays;
        if (caster_->occluded(Ray{origin, d, 0.0f, std::numeric_limits<float>::infinity()})) continue;
      }
      const auto y = samples_.basis(s);
      for (std::size_t i = 0; i < nc; ++i) acc[i] += static_cast<double>(c) * y[i];
    }
    for (std::size_t i = 0; i < nc; ++i) direct_[v * nc + i] = static_cast<float>(acc[i] * w);
  }
  return rays;
}

std::uint64_t TransferBaker::runBounce(std::size_t first, std::size_t last) {
  const auto nc = static_cast<std::size_t>(shCount(settings_.maxBand));
  std::vector<double> acc(3 * nc);
  std::uint64_t rays = 0;
  const double w = 4.0 / static_cast<double>(samples_.size());  // (1/π)(4π/N); ρ applied per channel below
  for (std::size_t v = first; v < last; ++v) {
    const Vec3f& n = mesh_.normals[v];
    const Vec3f origin = mesh_.positions[v] + offset_ * n;
    std::fill(acc.begin(), acc.end(), 0.0);
    for (std::size_t s = 0; s < samples_.size(); ++s) {
      const Vec3f& d = samples_.direction(s);
      const float c = n.dot(d);
      if (c <= 0.0f) continue;
      ++rays;
      const auto hit = caster_->intersect(Ray{origin, d, 0.0f, std::numeric_limits<float>::infinity()});
      if (!hit || !hit->frontFace) continue;  // sky (direct term) or the unlit inside of a surface
      const std::uint32_t* tri = &mesh_.indices[3 * static_cast<std::size_t>(hit->triangle)];
      const float b[3] = {1.0f - hit->u - hit->v, hit->u, hit->v};
      for (int k = 0; k < 3; ++k) {
        const double cw = static_cast<double>(c) * b[k];
        const float* src = &prev_[static_cast<std::size_t>(tri[k]) * 3 * nc];
        for (std::size_t i = 0; i < 3 * nc; ++i) acc[i] += cw * src[i];
      }
    }
    for (std::size_t ch = 0; ch < 3; ++ch) {
      const double rho = albedoAt(v, ch);
      for (std::size_t i = 0; i < nc; ++i) {
        const double direct = rho * direct_[v * nc + i];
        next_[(v * 3 + ch) * nc + i] = static_cast<float>(direct + rho * w * acc[ch * nc + i]);
        // What arrives (direct + bounced), without the receiver's ρ.
        if (!excluded_.empty())
          excluded_[(v * 3 + ch) * nc + i] = static_cast<float>(direct_[v * nc + i] + w * acc[ch * nc + i]);
      }
    }
  }
  return rays;
}

void TransferBaker::endPass(int pass) {
  if (settings_.kind != TransferKind::Interreflected) return;
  const auto nc = static_cast<std::size_t>(shCount(settings_.maxBand));
  if (pass == 0) {
    for (std::size_t v = 0; v < mesh_.vertexCount(); ++v) {
      for (std::size_t ch = 0; ch < 3; ++ch) {
        for (std::size_t i = 0; i < nc; ++i) prev_[(v * 3 + ch) * nc + i] = albedoAt(v, ch) * direct_[v * nc + i];
      }
    }
  } else {
    std::swap(prev_, next_);
  }
}

TransferSet TransferBaker::result() const {
  TransferSet t;
  t.kind = settings_.kind;
  t.maxBand = settings_.maxBand;
  t.samples = static_cast<std::uint32_t>(samples_.size());
  t.seed = settings_.seed;
  t.vertexCount = mesh_.vertexCount();
  if (settings_.kind == TransferKind::Interreflected) {
    t.channels = 3;
    t.bounces = settings_.bounces;
    t.coeffs = excluded_.empty() ? prev_ : excluded_;
    t.receiverAlbedoIncluded = excluded_.empty();
  } else {
    t.channels = 1;
    t.coeffs = direct_;
  }
  return t;
}

Result<TransferSet> bakeTransfer(const mesh::Mesh& m, const BakeSettings& s, const BakeProgress& progress,
                                 RayBackend backend) {
  auto baker = TransferBaker::create(m, s, backend);
  if (!baker) return baker.error();
  TransferBaker& b = *baker.value();
  const std::size_t n = b.vertexCount();
  const std::size_t total = n * static_cast<std::size_t>(b.passes());
  const std::size_t chunk = 256;
  for (int pass = 0; pass < b.passes(); ++pass) {
    for (std::size_t first = 0; first < n; first += chunk) {
      b.run(pass, first, first + chunk);
      if (progress) progress(static_cast<std::size_t>(pass) * n + std::min(first + chunk, n), total);
    }
    b.endPass(pass);
  }
  return b.result();
}

Vec3 shade(const TransferSet& t, std::size_t vertex, const std::array<std::vector<double>, 3>& light,
           const Vec3f& albedo) {
  Vec3 out = Vec3::Zero();
  const auto nc = static_cast<std::size_t>(t.coeffCount());
  for (int c = 0; c < 3; ++c) {
    const auto tr = t.at(vertex, t.channels == 3 ? c : 0);
    const std::size_t n = std::min(nc, light[static_cast<std::size_t>(c)].size());
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += static_cast<double>(tr[i]) * light[static_cast<std::size_t>(c)][i];
    out[c] = t.channels == 3 && t.receiverAlbedoIncluded ? sum : albedo[c] * sum;
  }
  return out;
}

}  // namespace facelight::prt
