#include "facelight/core/image.hpp"

#include <string>

namespace facelight {

std::string_view toString(PixelFormat f) {
  switch (f) {
    case PixelFormat::Gray8: return "GRAY8";
    case PixelFormat::Rgb8: return "RGB8";
    case PixelFormat::Bgr8: return "BGR8";
    case PixelFormat::Yuyv: return "YUYV";
    case PixelFormat::Nv12: return "NV12";
  }
  return "unknown";
}

int bytesPerPixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::Gray8: return 1;
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8: return 3;
    case PixelFormat::Yuyv: return 2;
    case PixelFormat::Nv12: return 1;
  }
  return 1;
}

Status ImageView::validate() const {
  if (data == nullptr) return makeError("image: no pixel data");
  if (width <= 0 || height <= 0)
    return makeError("image: size " + std::to_string(width) + "x" + std::to_string(height) + " is not positive");
  const std::size_t rowBytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(bytesPerPixel(format));
  if (stride < rowBytes)
    return makeError("image: stride " + std::to_string(stride) + " is shorter than a " + std::string(toString(format)) +
                     " row of " + std::to_string(rowBytes) + " bytes");
  if ((format == PixelFormat::Yuyv || format == PixelFormat::Nv12) && (width % 2) != 0)
    return makeError("image: " + std::string(toString(format)) + " needs an even width, got " + std::to_string(width));
  if (format == PixelFormat::Nv12 && (height % 2) != 0)
    return makeError("image: NV12 needs an even height, got " + std::to_string(height));
  return {};
}

}  // namespace facelight
