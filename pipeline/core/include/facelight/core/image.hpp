#pragma once
// A borrowed view of one camera frame: the pointer, the size, the format and the stride are always explicit
// (DESIGN.md §5.2). The view owns nothing; whoever hands it out keeps the buffer alive for the call.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "facelight/core/result.hpp"

namespace facelight {

enum class PixelFormat : std::uint8_t {
  Gray8,  ///< 1 byte per pixel
  Rgb8,   ///< 3 bytes per pixel, R G B
  Bgr8,   ///< 3 bytes per pixel, B G R (OpenCV's order)
  Yuyv,   ///< packed 4:2:2, 2 bytes per pixel (Y0 U Y1 V)
  Nv12,   ///< planar Y then interleaved UV at half resolution; `stride` is the Y stride, UV follows the Y plane
};

[[nodiscard]] std::string_view toString(PixelFormat f);
[[nodiscard]] int bytesPerPixel(PixelFormat f);  ///< of the first plane

struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;  ///< bytes from the start of one row to the next (first plane)
  PixelFormat format = PixelFormat::Gray8;

  [[nodiscard]] const std::uint8_t* row(int y) const { return data + static_cast<std::size_t>(y) * stride; }
  /// Rejects null data, non-positive sizes, a stride shorter than a row, odd widths for 4:2:2/4:2:0.
  [[nodiscard]] Status validate() const;
};

}  // namespace facelight
