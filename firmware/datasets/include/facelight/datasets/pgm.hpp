#pragma once
// Netpbm PGM (P5, binary, 8-bit) reading and writing. Header comments ('#' to end of line) are allowed anywhere in
// the header, as the format says; a file that is shorter than its header promises is an error, never a partial image.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"

namespace facelight::datasets {

struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< row-major, stride == width
  [[nodiscard]] ImageView view() const {
    return ImageView{pixels.data(), width, height, static_cast<std::size_t>(width), PixelFormat::Gray8};
  }
};

/// Parses a PGM held in memory; `name` is used in error messages.
[[nodiscard]] Result<GrayImage> parsePgm(const std::vector<std::uint8_t>& bytes, const std::string& name);
/// Reads a PGM file. Errors name the file and what is wrong (missing, not P5, bad header, truncated, maxval > 255).
[[nodiscard]] Result<GrayImage> readPgm(const std::filesystem::path& file);
[[nodiscard]] Status writePgm(const std::filesystem::path& file, const ImageView& gray);

}  // namespace facelight::datasets
