#include "facelight/datasets/pgm.hpp"

#include <cctype>
#include <fstream>
#include <iterator>

namespace facelight::datasets {
namespace {

// Header tokeniser: skips white space and '#' comments (which run to the end of the line).
class HeaderReader {
 public:
  explicit HeaderReader(const std::vector<std::uint8_t>& b) : b_(b) {}
  bool skipSpaceAndComments() {
    while (pos_ < b_.size()) {
      const auto c = b_[pos_];
      if (c == '#') {
        while (pos_ < b_.size() && b_[pos_] != '\n' && b_[pos_] != '\r') ++pos_;
      } else if (std::isspace(c)) {
        ++pos_;
      } else {
        return true;
      }
    }
    return false;
  }
  bool readUint(long& out) {
    if (!skipSpaceAndComments()) return false;
    long v = 0;
    std::size_t digits = 0;
    while (pos_ < b_.size() && std::isdigit(b_[pos_]) && digits < 9) {
      v = v * 10 + (b_[pos_] - '0');
      ++pos_;
      ++digits;
    }
    if (digits == 0 || (pos_ < b_.size() && std::isdigit(b_[pos_]))) return false;
    out = v;
    return true;
  }
  std::size_t pos() const { return pos_; }
  void advance() { ++pos_; }

 private:
  const std::vector<std::uint8_t>& b_;
  std::size_t pos_ = 0;
};

}  // namespace

Result<GrayImage> parsePgm(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5')
    return makeError(name + ": not a binary PGM (expected magic 'P5')");
  HeaderReader h(bytes);
  h.advance();
  h.advance();
  long w = 0, hgt = 0, maxval = 0;
  if (!h.readUint(w) || !h.readUint(hgt) || !h.readUint(maxval))
    return makeError(name + ": malformed PGM header (width, height and maxval expected)");
  if (w <= 0 || hgt <= 0 || w > 1 << 15 || hgt > 1 << 15)
    return makeError(name + ": PGM size " + std::to_string(w) + "x" + std::to_string(hgt) + " out of range");
  if (maxval <= 0 || maxval > 255)
    return makeError(name + ": PGM maxval " + std::to_string(maxval) + " unsupported (8-bit only)");
  // Exactly one white-space byte separates the header from the raster.
  if (h.pos() >= bytes.size() || !std::isspace(bytes[h.pos()]))
    return makeError(name + ": PGM header not terminated by white space");
  const std::size_t start = h.pos() + 1;
  const std::size_t need = static_cast<std::size_t>(w) * static_cast<std::size_t>(hgt);
  if (bytes.size() < start + need)
    return makeError(name + ": truncated PGM: header promises " + std::to_string(need) + " pixel bytes, file has " +
                     std::to_string(bytes.size() - std::min(bytes.size(), start)));
  GrayImage img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(hgt);
  img.pixels.assign(bytes.begin() + static_cast<std::ptrdiff_t>(start),
                    bytes.begin() + static_cast<std::ptrdiff_t>(start + need));
  if (maxval != 255) {
    for (auto& p : img.pixels) p = static_cast<std::uint8_t>(std::min<long>(255, (p * 255L + maxval / 2) / maxval));
  }
  return img;
}

Result<GrayImage> readPgm(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return makeError(file.string() + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return makeError(file.string() + ": read error");
  return parsePgm(bytes, file.string());
}

Status writePgm(const std::filesystem::path& file, const ImageView& gray) {
  if (auto s = gray.validate(); !s) return s;
  if (gray.format != PixelFormat::Gray8) return makeError(file.string() + ": writePgm needs a GRAY8 image");
  std::ofstream out(file, std::ios::binary);
  if (!out) return makeError(file.string() + ": cannot create");
  out << "P5\n" << gray.width << ' ' << gray.height << "\n255\n";
  for (int y = 0; y < gray.height; ++y) out.write(reinterpret_cast<const char*>(gray.row(y)), gray.width);
  if (!out) return makeError(file.string() + ": write failed");
  return {};
}

}  // namespace facelight::datasets
