#pragma once
// A colour texture as the find's asset carries it: 8-bit sRGB RGB texels (the renderer uploads them as GL_SRGB8 and
// samples linear light), rows tightly packed, the first row is v = 0 (OpenGL's upload order: the bottom of the
// picture), and a mip chain each level half the one before (box filter in linear light), down to 1×1.
#include <cstdint>
#include <vector>

#include "facelight/render/mesh.hpp"

namespace facelight::mesh {

struct TextureImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb{};  ///< sRGB, width·height·3 bytes, row 0 = v = 0
  [[nodiscard]] bool empty() const { return width <= 0 || height <= 0; }
};

struct TextureMips {
  std::vector<TextureImage> levels{};  ///< level 0 the largest; each next max(1, ⌊w/2⌋) × max(1, ⌊h/2⌋)
  bool repeat = true;                  ///< wrap mode: repeat (true) or clamp to edge
  [[nodiscard]] bool empty() const { return levels.empty(); }
};

/// The sRGB transfer function (IEC 61966-2-1), exact both ways.
[[nodiscard]] float srgbToLinear(float encoded);
[[nodiscard]] float linearToSrgb(float linear);
/// 8-bit sRGB → linear, through a table.
[[nodiscard]] float srgb8ToLinear(std::uint8_t v);

/// Downsizes (never enlarges) so the longer side is at most `maxSide` texels, area-averaging in linear light.
/// The aspect ratio is kept (each side rounded, at least 1).
[[nodiscard]] TextureImage downsize(const TextureImage& image, int maxSide);
/// The mip chain of `base` (its level 0 is `base`): each level the 2×2 box average (in linear light) of the one
/// before; an odd side folds its last row or column into the level's last texel.
[[nodiscard]] TextureMips buildMips(TextureImage base, bool repeat = true);

/// Linear-light RGB at texture coordinate `uv` of one level (bilinear, the wrap mode applied; v = 0 is row 0).
[[nodiscard]] Vec3f sampleLinear(const TextureImage& image, const Vec2f& uv, bool repeat = true);

/// Rejects: a size not width·height·3 bytes; levels that do not halve; an empty chain with levels.
[[nodiscard]] Status validate(const TextureMips& t);

}  // namespace facelight::mesh
