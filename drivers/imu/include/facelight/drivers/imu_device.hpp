#pragma once
// A polled IMU chip (or chip pair) and the live ImuSource that drives it from a clock.
// Thread safety: one thread (the IMU thread) owns a device and its source.
#include <memory>
#include <optional>
#include <string>

#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/imu_source.hpp"

namespace facelight::drivers {

/// Full-scale ranges and rates the device was configured with (the AHRS needs gyroRange for saturation).
struct ImuDeviceInfo {
  std::string name;
  double accelRange_mps2 = 0;
  double gyroRange_radps = 0;
  double magRange_uT = 0;
  double accelGyroRate_Hz = 0;
  double magRate_Hz = 0;
};

/// Chip axes to device axes: a signed permutation matrix (device = map * chip). The board file supplies it.
using AxisMap = Mat3;
[[nodiscard]] Status validateAxisMap(const AxisMap& m, const std::string& what);

class ImuDevice {
 public:
  virtual ~ImuDevice() = default;
  /// Reads the chip if it has new data: a sample stamped with the clock at the data-ready check; nullopt when
  /// nothing is new; an error naming chip, bus and reason on a bus fault, identity loss or stuck output.
  [[nodiscard]] virtual Result<std::optional<ImuSample>> poll() = 0;
  [[nodiscard]] virtual const ImuDeviceInfo& info() const = 0;
};

/// Detects frozen output: the same raw frame (all axes bit-identical) `limit` times in a row. With real sensor
/// noise in the LSBs this does not happen on a working chip.
class StuckDetector {
 public:
  explicit StuckDetector(int limit) : limit_(limit) {}
  /// Returns true when the frame has now repeated `limit` times.
  bool update(const std::uint8_t* frame, std::size_t size);
  void reset() { repeats_ = 0; }

 private:
  int limit_;
  int repeats_ = 0;
  std::uint8_t last_[32]{};
  std::size_t lastSize_ = 0;
};

/// Polls an ImuDevice every `pollInterval` until a sample arrives or the timeout passes.
class LiveImuSource final : public ImuSource {
 public:
  /// Borrows device and clock.
  LiveImuSource(ImuDevice& device, Clock& clock, Duration pollInterval) noexcept
      : device_(device), clock_(clock), pollInterval_(pollInterval) {}
  [[nodiscard]] ImuRead next(Duration timeout) override;
  [[nodiscard]] std::string describe() const override { return device_.info().name; }
  [[nodiscard]] std::uint64_t faults() const { return faults_; }

 private:
  ImuDevice& device_;
  Clock& clock_;
  Duration pollInterval_;
  std::uint64_t faults_ = 0;
};

// ---- raw decoding helpers shared by the chip drivers --------------------------------------------
[[nodiscard]] inline std::int16_t be16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] << 8 | p[1]));
}
[[nodiscard]] inline std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[1] << 8 | p[0]));
}
[[nodiscard]] inline bool atFullScale(std::int16_t v) { return v == INT16_MAX || v == INT16_MIN; }

}  // namespace facelight::drivers
