#include "facelight/light/estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "facelight/light/shape_warp.hpp"

namespace facelight::light {
namespace {

struct Pixel {
  float y = 0;
  Vec3f rgb{0, 0, 0};
  std::uint8_t lmax = 0, lmin = 0;
};

// Reads pixel (x, y) of the frame (caller checks bounds). For YUV formats only luma is read.
Pixel readPixel(const ImageView& f, int x, int y) {
  Pixel p;
  const std::uint8_t* row = f.row(y);
  switch (f.format) {
    case PixelFormat::Gray8:
      p.y = row[x];
      p.rgb = Vec3f::Constant(row[x]);
      p.lmax = p.lmin = row[x];
      break;
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8: {
      const std::uint8_t* px = row + 3 * x;
      const bool rgb = f.format == PixelFormat::Rgb8;
      const float r = rgb ? px[0] : px[2], g = px[1], b = rgb ? px[2] : px[0];
      p.rgb = Vec3f(r, g, b);
      p.y = 0.2126f * r + 0.7152f * g + 0.0722f * b;  // Rec. 709 luminance
      p.lmax = std::max({px[0], px[1], px[2]});
      p.lmin = std::min({px[0], px[1], px[2]});
      break;
    }
    case PixelFormat::Yuyv:
      p.y = row[2 * x];
      p.rgb = Vec3f::Constant(p.y);
      p.lmax = p.lmin = row[2 * x];
      break;
    case PixelFormat::Nv12:
      p.y = row[x];
      p.rgb = Vec3f::Constant(p.y);
      p.lmax = p.lmin = row[x];
      break;
  }
  return p;
}

// Linearisation of 8-bit-scale values: v ↦ 255 (v/255)^γ, tabulated at integer levels and interpolated between them
// (luminance of an RGB pixel is fractional), so a frame costs no pow() per pixel.
class Linearise {
 public:
  explicit Linearise(double gamma) : identity_(gamma == 1.0) {
    if (identity_) return;
    for (int v = 0; v < 257; ++v)
      lut_[static_cast<std::size_t>(v)] = static_cast<float>(255.0 * std::pow(std::min(v, 255) / 255.0, gamma));
  }
  float operator()(float v) const {
    if (identity_) return v;
    const float c = std::clamp(v, 0.0f, 255.0f);
    const auto i = static_cast<std::size_t>(c);
    const float f = c - static_cast<float>(i);
    return lut_[i] + f * (lut_[i + 1] - lut_[i]);
  }

 private:
  bool identity_;
  std::array<float, 257> lut_{};
};

// Nearest pixel index; the callers' coordinates are bounded by the frame (plus a margin), far from int overflow.
int nearest(double v) { return static_cast<int>(std::floor(v + 0.5)); }

}  // namespace

FaceObservation alignedCropObservation() {
  FaceObservation f;
  f.confidence = 1;
  return f;
}

Result<FaceSamples> prepareFaceSamples(const ImageView& frame, const FaceObservation& face, const FaceModel& model,
                                       const PrepareSettings& s, const ShapeWarp* warp) {
  if (auto st = frame.validate(); !st) return st.error();
  if (warp && !warp->empty() &&
      (warp->width != model.width || warp->height != model.height ||
       warp->shift.size() != static_cast<std::size_t>(model.width) * model.height))
    return makeError("shape warp: made for a " + std::to_string(warp->width) + "x" + std::to_string(warp->height) +
                     " model, this one is " + std::to_string(model.width) + "x" + std::to_string(model.height));
  const bool warped = warp && !warp->empty();
  if (!(face.scale > 0) || !std::isfinite(face.scale) || !face.offset.allFinite() || !std::isfinite(face.roll))
    return makeError("face observation: scale, roll and offset must be finite and the scale positive");
  FaceSamples out;
  out.width = model.width;
  out.height = model.height;
  const std::size_t n = static_cast<std::size_t>(model.width) * model.height;
  out.gray.assign(n, std::numeric_limits<float>::quiet_NaN());
  out.lightness.assign(n, 0);
  const bool colour = frame.format == PixelFormat::Rgb8 || frame.format == PixelFormat::Bgr8;
  if (colour) out.rgb.assign(n, Vec3f::Zero());
  // Frame pixels per model pixel, and the sub-grid that box-filters them.
  const double step = (face.poseFromLandmarks ? face.viewScale : face.scale) / model.scale;
  const int k = std::max(1, static_cast<int>(std::ceil(step - 1e-9)));
  const double c = std::cos(face.roll), sn = std::sin(face.roll);
  // Full pose: each model point is rotated with its depth before the projection (face.hpp), so a turned face's
  // nose and cheeks are read where they are in the image, not where a flat face would put them.
  const bool turned = face.poseFromLandmarks;
  const Mat3 R = face.R_cam_head.normalized().toRotationMatrix();
  if (turned &&
      (!R.allFinite() || !(face.viewScale > 0) || !std::isfinite(face.viewScale) || !face.viewOffset.allFinite()))
    return makeError("face observation: with a full pose, the rotation, view scale and view offset must be finite");
  const Linearise linearise(s.inputGamma);
  const int every = std::max(1, s.sampleStride);
  for (int my = 0; my < model.height; my += every) {
    for (int mx = 0; mx < model.width; mx += every) {
      float ysum = 0;
      Vec3f rgbsum = Vec3f::Zero();
      int lsum = 0, cnt = 0;
      bool inside = true;
      double depthCrop = 0;
      const Eigen::Vector2f shift = warped ? warp->shift[model.index(mx, my)] : Eigen::Vector2f::Zero();
      if (turned && !model.depth.empty()) {
        const float d = model.depth[model.index(mx, my)];
        depthCrop = std::isfinite(d) ? d / model.scale : 0.0;
      }
      for (int sy = 0; sy < k && inside; ++sy) {
        for (int sx = 0; sx < k && inside; ++sx) {
          // Sub-sample position in model pixels, then in crop pixels, then in the frame.
          const double px = mx - 0.5 + (sx + 0.5) / k, py = my - 0.5 + (sy + 0.5) / k;
          const double cx = fromScaledPixel(px, model.scale) + shift.x(),
                       cy = fromScaledPixel(py, model.scale) + shift.y();
          double fx, fy;
          if (turned) {
            const Vec3 q = R * Vec3(cx, cy, depthCrop);
            fx = face.viewScale * q.x() + face.viewOffset.x();
            fy = face.viewScale * q.y() + face.viewOffset.y();
          } else {
            fx = face.scale * (c * cx - sn * cy) + face.offset.x();
            fy = face.scale * (sn * cx + c * cy) + face.offset.y();
          }
          if (!(std::abs(fx) < 1e9 && std::abs(fy) < 1e9)) {
            inside = false;
            break;
          }
          const int ix = nearest(fx), iy = nearest(fy);
          if (ix < 0 || iy < 0 || ix >= frame.width || iy >= frame.height) {
            inside = false;
            break;
          }
          const Pixel p = readPixel(frame, ix, iy);
          if (colour) {
            // The luminance of the linearised channels (not the linearised luminance of the codes: the gamma
            // does not commute with the weighted sum).
            const Vec3f lin(linearise(p.rgb.x()), linearise(p.rgb.y()), linearise(p.rgb.z()));
            rgbsum += lin;
            ysum += 0.2126f * lin.x() + 0.7152f * lin.y() + 0.0722f * lin.z();
          } else {
            ysum += linearise(p.y);
          }
          lsum += (p.lmax + p.lmin) / 2;
          ++cnt;
        }
      }
      if (!inside || cnt == 0) continue;
      const auto i = model.index(mx, my);
      out.gray[i] = ysum / cnt;
      if (colour) out.rgb[i] = rgbsum / static_cast<float>(cnt);
      out.lightness[i] = static_cast<std::uint8_t>(lsum / cnt);
    }
  }
  return out;
}

std::optional<FaceSamples> prepareStage(const ImageView& frame, const FaceObservation& face, const FaceModel& model,
                                        const PrepareSettings& s, LightEstimate& estimate, StageTimer& timer,
                                        const ShapeWarp* warp) {
  auto samples = prepareFaceSamples(frame, face, model, s, warp);
  if (!samples) {
    estimate.failure = samples.error().message;
    return std::nullopt;
  }
  timer.lap("prepare");
  return std::move(*samples);
}

LightEstimate FrontalGuess::estimate(const ImageView& frame, const FaceObservation&) {
  LightEstimate e;
  if (auto st = frame.validate(); !st) {
    e.failure = st.error().message;
    return e;
  }
  e.valid = true;
  e.lights.push_back(DirectionalLight{Vec3(0, 0, -1), 1.0, kPi / 2, 0.0});
  return e;
}

}  // namespace facelight::light
