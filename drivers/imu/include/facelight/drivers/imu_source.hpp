#pragma once
// ImuSource: where the IMU thread gets samples. Implemented by LiveImuSource (a chip driver polled on a clock)
// and by the recording replay. Thread safety: one consumer thread calls next().
#include <string>

#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"

namespace facelight::drivers {

enum class ImuReadStatus : std::uint8_t {
  Sample,       ///< `sample` holds a new sample
  Timeout,      ///< nothing arrived within the timeout (not an error by itself)
  EndOfStream,  ///< a replay reached its end
  Fault,        ///< the device or file failed; `error` says how. The source may recover on a later call.
};

struct ImuRead {
  ImuReadStatus status = ImuReadStatus::Timeout;
  ImuSample sample;
  Error error;
};

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Waits up to `timeout` for the next sample. Samples come in non-decreasing stamp order.
  [[nodiscard]] virtual ImuRead next(Duration timeout) = 0;
  /// "ICM-20948 @0x68 on /dev/i2c-1", "replay run-0042.imu", ...
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace facelight::drivers
