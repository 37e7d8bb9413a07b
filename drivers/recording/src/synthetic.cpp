#include "facelight/drivers/recording/synthetic.hpp"

namespace facelight::drivers::recording {

std::vector<FramePlane> OwnedFrame::planes() const {
  std::vector<FramePlane> out;
  for (std::size_t i = 0; i < planeBytes.size(); ++i)
    out.push_back({planeBytes[i].data(), planeBytes[i].size(), info.format.planes[i].stride, -1, 0});
  return out;
}

OwnedFrame makeSyntheticFrame(const FrameFormat& format, std::string stream, std::uint32_t sequence, Timestamp stamp) {
  OwnedFrame f;
  f.info.stream = std::move(stream);
  f.info.format = format;
  f.info.sequence = sequence;
  f.info.stamp = stamp;
  f.info.controls.exposure_us = 1000 + static_cast<std::int32_t>(sequence % 97);
  f.info.controls.analogueGain = 1.0 + 0.125 * (sequence % 8);
  f.info.controls.whiteBalance_K = 5000;
  f.info.controls.autoExposure = (sequence % 2) == 0;
  f.info.controls.autoWhiteBalance = true;
  for (std::size_t p = 0; p < format.planes.size(); ++p) {
    std::vector<std::uint8_t> b(format.planes[p].size);
    // xorshift-style mix of (frame, plane, offset): deterministic, different everywhere, cheap.
    std::uint32_t s = sequence * 2654435761u + static_cast<std::uint32_t>(p) * 40503u + 1u;
    for (std::size_t i = 0; i < b.size(); ++i) {
      s ^= s << 13;
      s ^= s >> 17;
      s ^= s << 5;
      b[i] = static_cast<std::uint8_t>(s >> 24);
    }
    f.planeBytes.push_back(std::move(b));
  }
  return f;
}

FrameFormat rawFormat(std::uint32_t code, int width, int height, std::uint32_t stridePadding) {
  FrameFormat f;
  f.fourcc = code;
  f.width = width;
  f.height = height;
  for (const PlaneGeometry& g : planeGeometry(code, width, height)) {
    const std::uint32_t stride = g.rowBytes + stridePadding;
    f.planes.push_back({stride, stride * g.rows});
  }
  return f;
}

}  // namespace facelight::drivers::recording
