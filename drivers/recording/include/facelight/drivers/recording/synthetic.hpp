#pragma once
// Deterministic synthetic frames (a test pattern that differs per pixel, per row padding byte and per frame), used
// to make recordings for tests, benchmarks and the fake V4L2 device when no field recording is at hand.
#include <cstdint>
#include <vector>

#include "facelight/drivers/frame_source.hpp"

namespace facelight::drivers::recording {

struct OwnedFrame {
  FrameInfo info;
  std::vector<std::vector<std::uint8_t>> planeBytes;
  /// Plane descriptors pointing into planeBytes (valid while this object is alive and unmoved-from).
  [[nodiscard]] std::vector<FramePlane> planes() const;
};

/// Fills every byte of every plane (padding included) for a raw format. `format` must validate.
[[nodiscard]] OwnedFrame makeSyntheticFrame(const FrameFormat& format, std::string stream, std::uint32_t sequence,
                                            Timestamp stamp);

/// A single-buffer raw format with the given stride padding (bytes beyond the minimum row).
[[nodiscard]] FrameFormat rawFormat(std::uint32_t fourcc, int width, int height, std::uint32_t stridePadding = 0);

}  // namespace facelight::drivers::recording
