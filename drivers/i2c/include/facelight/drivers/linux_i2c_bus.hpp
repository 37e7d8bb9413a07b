#pragma once
// Linux i2c-dev backend: /dev/i2c-N with I2C_RDWR combined transactions (linux/i2c-dev.h, linux/i2c.h;
// Documentation/i2c/dev-interface.rst). The kernel's own retry count (I2C_RETRIES) is set to 0 so that every
// fault is seen and counted here; wrap the bus in RetryingI2cBus for the retry/back-off policy.
// Thread safety: one thread at a time.
#include <memory>
#include <string>

#include "facelight/drivers/i2c_bus.hpp"

namespace facelight::drivers {

/// Owns a file descriptor; closes it exactly once.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept;
  ~UniqueFd();
  [[nodiscard]] int get() const { return fd_; }
  [[nodiscard]] bool valid() const { return fd_ >= 0; }
  int release() {
    const int f = fd_;
    fd_ = -1;
    return f;
  }

 private:
  int fd_ = -1;
};

struct LinuxI2cOptions {
  std::string device = "/dev/i2c-1";
  int adapterTimeout_ms = 20;  ///< I2C_TIMEOUT (kernel units of 10 ms; rounded up). Bounds a stalled slave.
};

class LinuxI2cBus final : public I2cBus {
 public:
  /// Opens the device node and checks that the adapter supports plain I2C (I2C_FUNCS & I2C_FUNC_I2C).
  [[nodiscard]] static Result<std::unique_ptr<LinuxI2cBus>> open(const LinuxI2cOptions& options);

  [[nodiscard]] I2cStatus transfer(std::span<I2cMessage> messages) override;
  [[nodiscard]] std::string name() const override { return device_; }
  [[nodiscard]] I2cStats stats() const override { return stats_; }

 private:
  LinuxI2cBus(UniqueFd fd, std::string device) : fd_(std::move(fd)), device_(std::move(device)) {}
  UniqueFd fd_;
  std::string device_;
  I2cStats stats_;
};

/// Maps an errno from I2C_RDWR to a fault kind (Documentation/i2c/fault-codes.rst).
[[nodiscard]] I2cFault faultFromErrno(int err);

}  // namespace facelight::drivers
