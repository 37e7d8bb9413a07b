#include "facelight/light/face_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace facelight::light {
namespace {

constexpr char kMagic[4] = {'F', 'L', 'F', 'M'};
constexpr std::uint32_t kVersion = 1;

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), bitwise: the model is read once at start-up.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  void bytes(const void* p, std::size_t n) {
    if (n == 0) return;  // an empty field may have no storage (data() == nullptr)
    const auto* b = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  }
  std::vector<std::uint8_t> out;
};

class Reader {
 public:
  explicit Reader(const std::vector<std::uint8_t>& b, std::size_t end) : b_(b), end_(end) {}
  template <class T>
  bool get(T& v, const char* what) {
    return bytes(&v, sizeof(T), what);
  }
  bool bytes(void* p, std::size_t n, const char* what) {
    if (n == 0) return true;  // memcpy's pointers must be valid even for 0 bytes
    if (n > end_ - pos_) {
      error = std::string("face model: truncated in ") + what + " at byte " + std::to_string(pos_);
      return false;
    }
    std::memcpy(p, b_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  std::size_t pos() const { return pos_; }
  std::string error;

 private:
  const std::vector<std::uint8_t>& b_;
  std::size_t end_;
  std::size_t pos_ = 0;
};

}  // namespace

std::size_t FaceModel::validCount() const {
  return static_cast<std::size_t>(std::count(valid.begin(), valid.end(), std::uint8_t{1}));
}

Status FaceModel::validate() const {
  if (width <= 0 || height <= 0) return makeError("face model: size is not positive");
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (normal.size() != n || albedo.size() != n || depth.size() != n || valid.size() != n || reliability.size() != n)
    return makeError("face model: per-pixel arrays do not match " + std::to_string(width) + "x" +
                     std::to_string(height));
  if (!(scale > 0) || !std::isfinite(scale)) return makeError("face model: scale must be positive");
  if (modes.size() != modeSigma.size() * n * 3) return makeError("face model: shape modes do not match the size");
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    if (!normal[i].allFinite() || std::abs(normal[i].norm() - 1.0f) > 1e-3f)
      return makeError("face model: normal at pixel " + std::to_string(i) + " is not a unit vector");
    if (!std::isfinite(albedo[i]) || albedo[i] < 0 || !std::isfinite(depth[i]))
      return makeError("face model: albedo or depth at pixel " + std::to_string(i) + " is not finite");
  }
  return {};
}

std::vector<std::uint8_t> serializeFaceModel(const FaceModel& m) {
  Writer w;
  w.bytes(kMagic, 4);
  w.put(kVersion);
  w.put(static_cast<std::uint32_t>(m.width));
  w.put(static_cast<std::uint32_t>(m.height));
  w.put(m.scale);
  w.put(static_cast<std::uint32_t>(m.cropWidth));
  w.put(static_cast<std::uint32_t>(m.cropHeight));
  w.put(static_cast<std::uint32_t>(m.landmarks.size()));
  w.put(static_cast<std::uint32_t>(m.provenance.size()));
  w.bytes(m.provenance.data(), m.provenance.size());
  for (const auto& n : m.normal) w.bytes(n.data(), 3 * sizeof(float));
  w.bytes(m.albedo.data(), m.albedo.size() * sizeof(float));
  w.bytes(m.depth.data(), m.depth.size() * sizeof(float));
  w.bytes(m.valid.data(), m.valid.size());
  w.bytes(m.reliability.data(), m.reliability.size() * sizeof(float));
  w.put(static_cast<std::uint32_t>(m.modeSigma.size()));
  w.bytes(m.modeSigma.data(), m.modeSigma.size() * sizeof(float));
  w.bytes(m.modes.data(), m.modes.size() * sizeof(float));
  for (const auto& p : m.landmarks) w.bytes(p.data(), 3 * sizeof(double));
  w.put(crc32(w.out.data(), w.out.size()));
  return std::move(w.out);
}

Result<FaceModel> parseFaceModel(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    return makeError("face model: bad magic (expected 'FLFM' at byte 0)");
  if (bytes.size() < 12) return makeError("face model: truncated header");
  const std::size_t body = bytes.size() - 4;
  std::uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + body, 4);
  Reader r(bytes, body);
  char magic[4];
  std::uint32_t version = 0, w = 0, h = 0, cw = 0, ch = 0, nl = 0, np = 0;
  FaceModel m;
  if (!r.bytes(magic, 4, "magic") || !r.get(version, "version")) return makeError(r.error);
  if (version != kVersion)
    return makeError("face model: version " + std::to_string(version) + " unsupported (this build reads " +
                     std::to_string(kVersion) + ")");
  if (!r.get(w, "width") || !r.get(h, "height") || !r.get(m.scale, "scale") || !r.get(cw, "crop width") ||
      !r.get(ch, "crop height") || !r.get(nl, "landmark count") || !r.get(np, "provenance length"))
    return makeError(r.error);
  if (w == 0 || h == 0 || w > 4096 || h > 4096 || nl > 1000 || np > (1u << 20))
    return makeError("face model: header values out of range (size " + std::to_string(w) + "x" + std::to_string(h) +
                     ", " + std::to_string(nl) + " landmarks)");
  if (crc32(bytes.data(), body) != stored) return makeError("face model: checksum mismatch (file corrupted)");
  m.width = static_cast<int>(w);
  m.height = static_cast<int>(h);
  m.cropWidth = static_cast<int>(cw);
  m.cropHeight = static_cast<int>(ch);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  m.provenance.resize(np);
  m.normal.resize(n);
  m.albedo.resize(n);
  m.depth.resize(n);
  m.valid.resize(n);
  m.reliability.resize(n);
  m.landmarks.resize(nl);
  if (!r.bytes(m.provenance.data(), np, "provenance")) return makeError(r.error);
  for (auto& v : m.normal)
    if (!r.bytes(v.data(), 3 * sizeof(float), "normals")) return makeError(r.error);
  if (!r.bytes(m.albedo.data(), n * sizeof(float), "albedo") || !r.bytes(m.depth.data(), n * sizeof(float), "depth") ||
      !r.bytes(m.valid.data(), n, "mask") || !r.bytes(m.reliability.data(), n * sizeof(float), "reliability"))
    return makeError(r.error);
  std::uint32_t nm = 0;
  if (!r.get(nm, "mode count")) return makeError(r.error);
  if (nm > 64) return makeError("face model: " + std::to_string(nm) + " shape modes is out of range");
  m.modeSigma.resize(nm);
  m.modes.resize(static_cast<std::size_t>(nm) * n * 3);
  if (!r.bytes(m.modeSigma.data(), nm * sizeof(float), "mode sigmas") ||
      !r.bytes(m.modes.data(), m.modes.size() * sizeof(float), "modes"))
    return makeError(r.error);
  for (auto& p : m.landmarks)
    if (!r.bytes(p.data(), 3 * sizeof(double), "landmarks")) return makeError(r.error);
  if (r.pos() != body) return makeError("face model: " + std::to_string(body - r.pos()) + " unexpected trailing bytes");
  if (auto s = m.validate(); !s) return s.error();
  return m;
}

FaceModel resampleFaceModel(const FaceModel& m, double newScale) {
  FaceModel out;
  const double f = newScale / m.scale;  // new pixels per old pixel
  out.scale = newScale;
  out.cropWidth = m.cropWidth;
  out.cropHeight = m.cropHeight;
  out.width = std::max(1, static_cast<int>(std::lround(m.width * f)));
  out.height = std::max(1, static_cast<int>(std::lround(m.height * f)));
  out.provenance = m.provenance + "; resampled to scale " + std::to_string(newScale);
  const std::size_t n = static_cast<std::size_t>(out.width) * out.height;
  out.normal.assign(n, Vec3f::Zero());
  out.albedo.assign(n, 0.f);
  out.depth.assign(n, 0.f);
  out.valid.assign(n, 0);
  out.reliability.assign(n, 0.f);
  // Modes keep their per-subject standard deviation; resampling averages them like the other fields.
  out.modeSigma = m.modeSigma;
  out.modes.assign(m.modeSigma.size() * n * 3, 0.f);
  // Box-average when shrinking (each new pixel covers 1/f old pixels), bilinear when growing.
  const int r = std::max(0, static_cast<int>(std::floor(0.5 / f - 0.5 + 1e-9)));
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      const double sx = fromScaledPixel(x, f), sy = fromScaledPixel(y, f);
      const int x0 = static_cast<int>(std::floor(sx)), y0 = static_cast<int>(std::floor(sy));
      const double fx = sx - x0, fy = sy - y0;
      Vec3f nsum = Vec3f::Zero();
      std::vector<double> msum(m.modes.empty() ? 0 : m.modeSigma.size() * 3, 0.0);
      double asum = 0, dsum = 0, rsum = 0, wsum = 0;
      bool ok = true;
      for (int dy = -r; dy <= r + 1 && ok; ++dy) {
        for (int dx = -r; dx <= r + 1 && ok; ++dx) {
          const int xx = x0 + dx, yy = y0 + dy;
          double wx = r > 0 ? 1.0 : (dx == 0 ? 1 - fx : fx);
          double wy = r > 0 ? 1.0 : (dy == 0 ? 1 - fy : fy);
          if (r > 0 && (dx == r + 1 || dy == r + 1)) continue;  // box of (2r+1)² when shrinking
          if (xx < 0 || yy < 0 || xx >= m.width || yy >= m.height) {
            if (wx * wy > 0) ok = false;
            continue;
          }
          const double w = wx * wy;
          if (w <= 0) continue;
          const auto i = m.index(xx, yy);
          if (!m.valid[i]) {
            ok = false;
            continue;
          }
          nsum += static_cast<float>(w) * m.normal[i];
          asum += w * m.albedo[i];
          dsum += w * m.depth[i];
          rsum += w * m.reliability[i];
          for (std::size_t k = 0; k < m.modeSigma.size(); ++k)
            for (int c = 0; c < 3; ++c) msum[k * 3 + c] += w * m.modes[(k * m.normal.size() + i) * 3 + c];
          wsum += w;
        }
      }
      const auto o = out.index(x, y);
      if (!ok || wsum <= 0 || nsum.norm() < 1e-6f) continue;
      out.valid[o] = 1;
      out.normal[o] = nsum.normalized();
      out.albedo[o] = static_cast<float>(asum / wsum);
      out.depth[o] = static_cast<float>(dsum / wsum * f);  // depth is in model pixels
      out.reliability[o] = static_cast<float>(rsum / wsum);
      for (std::size_t k = 0; k < m.modeSigma.size(); ++k)
        for (int c = 0; c < 3; ++c) out.modes[(k * n + o) * 3 + c] = static_cast<float>(msum[k * 3 + c] / wsum);
    }
  }
  for (const auto& p : m.landmarks)
    out.landmarks.push_back(Vec3(toScaledPixel(p.x(), f), toScaledPixel(p.y(), f), p.z() * f));
  return out;
}

HorizonMap computeHorizonMap(const FaceModel& m, int bins, int maxSteps) {
  HorizonMap h;
  h.width = m.width;
  h.height = m.height;
  h.bins = bins;
  h.slope.assign(static_cast<std::size_t>(m.width) * m.height * bins, -std::numeric_limits<float>::infinity());
  // The nearest occluder can be at most (z_p − min z)/t steep at step t: once that falls below the steepest slope
  // found, no later step can beat it and the march stops (exact; it cuts the work several-fold on a face).
  float zmin = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < m.valid.size(); ++i)
    if (m.valid[i]) zmin = std::min(zmin, m.depth[i]);
  std::vector<double> cs(static_cast<std::size_t>(bins)), sn(static_cast<std::size_t>(bins));
  for (int k = 0; k < bins; ++k) {
    cs[static_cast<std::size_t>(k)] = std::cos(2.0 * kPi * k / bins);
    sn[static_cast<std::size_t>(k)] = std::sin(2.0 * kPi * k / bins);
  }
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const auto i = m.index(x, y);
      if (!m.valid[i]) continue;
      const float rise = m.depth[i] - zmin;  // ≥ 0
      for (int k = 0; k < bins; ++k) {
        const double cx = cs[static_cast<std::size_t>(k)], cy = sn[static_cast<std::size_t>(k)];
        float best = -std::numeric_limits<float>::infinity();
        for (int t = 1; t <= maxSteps; ++t) {
          if (rise / static_cast<float>(t) < best) break;
          const double qx = x + cx * t, qy = y + cy * t;
          const int ix = static_cast<int>(std::lround(qx)), iy = static_cast<int>(std::lround(qy));
          if (ix < 0 || iy < 0 || ix >= m.width || iy >= m.height) break;
          const auto j = m.index(ix, iy);
          if (!m.valid[j]) continue;  // holes (eyes, nostrils masked out) do not occlude
          const float s = static_cast<float>((m.depth[i] - m.depth[j]) / t);
          best = std::max(best, s);
        }
        h.slope[i * bins + k] = best;
      }
    }
  }
  return h;
}

namespace {
double horizonSlope(const HorizonMap& h, std::size_t pixel, const Vec3& l) {
  double phi = std::atan2(l.y(), l.x());
  if (phi < 0) phi += 2 * kPi;
  const double b = phi / (2 * kPi) * h.bins;
  const int k0 = static_cast<int>(std::floor(b)) % h.bins;
  const int k1 = (k0 + 1) % h.bins;
  const double f = b - std::floor(b);
  const float s0 = h.slope[pixel * h.bins + k0], s1 = h.slope[pixel * h.bins + k1];
  if (!std::isfinite(s0)) return s1;
  if (!std::isfinite(s1)) return s0;
  return (1 - f) * s0 + f * s1;
}
}  // namespace

bool HorizonMap::visible(std::size_t pixel, const Vec3& l) const {
  const double rho = std::hypot(l.x(), l.y());
  if (rho < 1e-9) return l.z() < 0;  // straight at or away from the camera
  return horizonSlope(*this, pixel, l) <= -l.z() / rho;
}

}  // namespace facelight::light
