#include "facelight/render/texture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace facelight::mesh {

float srgbToLinear(float e) { return e <= 0.04045f ? e / 12.92f : std::pow((e + 0.055f) / 1.055f, 2.4f); }

float linearToSrgb(float l) {
  l = std::clamp(l, 0.0f, 1.0f);
  return l <= 0.0031308f ? 12.92f * l : 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

float srgb8ToLinear(std::uint8_t v) {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[static_cast<std::size_t>(i)] = srgbToLinear(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return table[v];
}

namespace {

std::uint8_t encode8(float linear) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(linearToSrgb(linear), 0.0f, 1.0f) * 255.0f));
}

/// Area average of `src` into dw × dh: each destination texel the mean of the source area it covers (partial
/// texels weighted by their covered fraction), in linear light.
TextureImage areaResample(const TextureImage& src, int dw, int dh) {
  TextureImage out;
  out.width = dw;
  out.height = dh;
  out.rgb.resize(static_cast<std::size_t>(dw) * static_cast<std::size_t>(dh) * 3);
  const double sx = static_cast<double>(src.width) / dw, sy = static_cast<double>(src.height) / dh;
  // Per destination column: the source columns and their weights (separable).
  struct Tap {
    int index;
    double weight;
  };
  auto taps = [](int dstSize, double scale, int srcSize) {
    std::vector<std::vector<Tap>> t(static_cast<std::size_t>(dstSize));
    for (int d = 0; d < dstSize; ++d) {
      const double a = d * scale, b = (d + 1) * scale;
      for (int s = static_cast<int>(std::floor(a)); s < std::min(srcSize, static_cast<int>(std::ceil(b))); ++s) {
        const double w = std::min<double>(b, s + 1) - std::max<double>(a, s);
        if (w > 1e-12) t[static_cast<std::size_t>(d)].push_back({s, w / scale});
      }
    }
    return t;
  };
  const auto tx = taps(dw, sx, src.width), ty = taps(dh, sy, src.height);
  // Rows of the source decoded once per use: horizontal pass into linear floats, then vertical.
  std::vector<float> horiz(static_cast<std::size_t>(src.height) * static_cast<std::size_t>(dw) * 3);
  for (int y = 0; y < src.height; ++y) {
    const std::uint8_t* row = src.rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(src.width) * 3;
    for (int x = 0; x < dw; ++x) {
      double acc[3] = {0, 0, 0};
      for (const Tap& t : tx[static_cast<std::size_t>(x)]) {
        for (int c = 0; c < 3; ++c) acc[c] += t.weight * srgb8ToLinear(row[3 * static_cast<std::size_t>(t.index) + c]);
      }
      for (int c = 0; c < 3; ++c)
        horiz[(static_cast<std::size_t>(y) * static_cast<std::size_t>(dw) + static_cast<std::size_t>(x)) * 3 + c] =
            static_cast<float>(acc[c]);
    }
  }
  for (int y = 0; y < dh; ++y) {
    for (int x = 0; x < dw; ++x) {
      double acc[3] = {0, 0, 0};
      for (const Tap& t : ty[static_cast<std::size_t>(y)]) {
        for (int c = 0; c < 3; ++c)
          acc[c] +=
              t.weight *
              horiz[(static_cast<std::size_t>(t.index) * static_cast<std::size_t>(dw) + static_cast<std::size_t>(x)) *
                        3 +
                    c];
      }
      for (int c = 0; c < 3; ++c)
        out.rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(dw) + static_cast<std::size_t>(x)) * 3 + c] =
            encode8(static_cast<float>(acc[c]));
    }
  }
  return out;
}

}  // namespace

TextureImage downsize(const TextureImage& image, int maxSide) {
  maxSide = std::max(1, maxSide);
  const int longer = std::max(image.width, image.height);
  if (image.empty() || longer <= maxSide) return image;
  const double f = static_cast<double>(maxSide) / longer;
  const int w = std::max(1, static_cast<int>(std::lround(image.width * f)));
  const int h = std::max(1, static_cast<int>(std::lround(image.height * f)));
  return areaResample(image, w, h);
}

TextureMips buildMips(TextureImage base, bool repeat) {
  TextureMips t;
  t.repeat = repeat;
  if (base.empty()) return t;
  t.levels.push_back(std::move(base));
  while (t.levels.back().width > 1 || t.levels.back().height > 1) {
    const TextureImage& prev = t.levels.back();
    // Halving with the odd last row/column folded in is exactly the area average to ⌊w/2⌋ × ⌊h/2⌋.
    TextureImage next = areaResample(prev, std::max(1, prev.width / 2), std::max(1, prev.height / 2));
    t.levels.push_back(std::move(next));
  }
  return t;
}

Vec3f sampleLinear(const TextureImage& image, const Vec2f& uv, bool repeat) {
  if (image.empty()) return Vec3f(0, 0, 0);
  const float fx = uv.x() * static_cast<float>(image.width) - 0.5f;
  const float fy = uv.y() * static_cast<float>(image.height) - 0.5f;
  const float x0f = std::floor(fx), y0f = std::floor(fy);
  const float ax = fx - x0f, ay = fy - y0f;
  auto wrap = [repeat](long i, int n) {
    if (repeat) return static_cast<int>(((i % n) + n) % n);
    return static_cast<int>(std::clamp<long>(i, 0, n - 1));
  };
  auto texel = [&](long x, long y) {
    const std::size_t o = (static_cast<std::size_t>(wrap(y, image.height)) * static_cast<std::size_t>(image.width) +
                           static_cast<std::size_t>(wrap(x, image.width))) *
                          3;
    return Vec3f(srgb8ToLinear(image.rgb[o]), srgb8ToLinear(image.rgb[o + 1]), srgb8ToLinear(image.rgb[o + 2]));
  };
  if (!std::isfinite(fx) || !std::isfinite(fy)) return texel(0, 0);
  const auto x0 = static_cast<long>(x0f), y0 = static_cast<long>(y0f);
  return (1 - ay) * ((1 - ax) * texel(x0, y0) + ax * texel(x0 + 1, y0)) +
         ay * ((1 - ax) * texel(x0, y0 + 1) + ax * texel(x0 + 1, y0 + 1));
}

Status validate(const TextureMips& t) {
  for (std::size_t l = 0; l < t.levels.size(); ++l) {
    const TextureImage& im = t.levels[l];
    const std::string who = "texture level " + std::to_string(l) + ": ";
    if (im.empty()) return makeError(who + "is empty");
    if (im.rgb.size() != static_cast<std::size_t>(im.width) * static_cast<std::size_t>(im.height) * 3)
      return makeError(who + std::to_string(im.rgb.size()) + " bytes for " + std::to_string(im.width) + "x" +
                       std::to_string(im.height) + " RGB");
    if (l > 0) {
      const int w = std::max(1, t.levels[0].width >> l), h = std::max(1, t.levels[0].height >> l);
      if (im.width != w || im.height != h)
        return makeError(who + std::to_string(im.width) + "x" + std::to_string(im.height) + ", expected " +
                         std::to_string(w) + "x" + std::to_string(h) + " (half the level before)");
    }
  }
  return {};
}

}  // namespace facelight::mesh
