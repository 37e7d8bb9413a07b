#pragma once
// The I2C bus interface every chip driver talks through. Implementations: LinuxI2cBus (/dev/i2c-N, I2C_RDWR),
// RetryingI2cBus (retry with back-off around any bus) and SimI2cBus (register-level chip simulators, fault
// injection) — so the driver code the tests exercise is the code that runs on the unit.
//
// A transfer is one I2C_RDWR combined transaction: the messages are joined by repeated STARTs, one STOP at the
// end. A failed transfer is an error, never a buffer of zeros (the read data is unspecified on failure).
// Thread safety: one bus object is used by one thread at a time (the IMU thread).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "facelight/core/result.hpp"

namespace facelight::drivers {

/// What kind of failure the adapter reported (Documentation/i2c/fault-codes.rst in the Linux tree).
enum class I2cFault : std::uint8_t {
  None,
  Nack,             ///< no ACK for the address or a data byte (ENXIO / EREMOTEIO)
  ArbitrationLost,  ///< another master won the bus (EAGAIN)
  Timeout,          ///< the adapter timed out, e.g. a slave stretching SCL forever (ETIMEDOUT)
  BusError,         ///< bus protocol violation, short transfer (EPROTO, EIO, EBADMSG, short count)
  Unsupported,      ///< the adapter cannot do this transfer (EOPNOTSUPP, EINVAL)
  Device,           ///< the device node failed (ENODEV after unplug, EBADF, ...)
};
[[nodiscard]] std::string_view toString(I2cFault f);
/// Faults worth retrying: the bus may be fine a moment later. A NACK is retried too: chips NACK while busy
/// (e.g. during reset); the retry budget bounds the cost when the device is really absent.
[[nodiscard]] constexpr bool isTransient(I2cFault f) {
  return f == I2cFault::Nack || f == I2cFault::ArbitrationLost || f == I2cFault::Timeout || f == I2cFault::BusError;
}

/// Status of a transfer: ok, or a fault kind with a message naming the bus, address and reason.
class [[nodiscard]] I2cStatus {
 public:
  I2cStatus() = default;
  I2cStatus(I2cFault fault, Error error) : fault_(fault), error_(std::move(error)) {}
  [[nodiscard]] bool ok() const { return fault_ == I2cFault::None; }
  explicit operator bool() const { return ok(); }
  [[nodiscard]] I2cFault fault() const { return fault_; }
  [[nodiscard]] const Error& error() const { return error_; }
  [[nodiscard]] Status toStatus() const { return ok() ? Status{} : Status{error_}; }

 private:
  I2cFault fault_ = I2cFault::None;
  Error error_;
};

/// One message of a combined transaction. `data` is borrowed for the call.
struct I2cMessage {
  std::uint16_t address = 0;  ///< 7-bit slave address
  bool read = false;
  std::span<std::uint8_t> data;
};

/// Counters a bus keeps for diagnostics (cumulative since construction).
struct I2cStats {
  std::uint64_t transfers = 0;
  std::uint64_t failures = 0;  ///< transfers that finally failed (after any retries)
  std::uint64_t retries = 0;
  std::uint64_t nacks = 0;
  std::uint64_t arbitrationLosses = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t busErrors = 0;
};

/// Counts one final failure of kind `fault` in `stats` (failures and the per-kind counter).
void countFailure(I2cStats& stats, I2cFault fault);

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  /// One combined transaction (repeated START between messages). Empty message lists are rejected.
  [[nodiscard]] virtual I2cStatus transfer(std::span<I2cMessage> messages) = 0;
  /// For messages: "/dev/i2c-1", "sim-i2c", ...
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual I2cStats stats() const = 0;
};

// ---- register helpers (8-bit register address, auto-increment handled by the chip) ---------------------
/// Write `reg`, then read out.size() bytes with a repeated START.
[[nodiscard]] I2cStatus readRegisters(I2cBus& bus, std::uint16_t address, std::uint8_t reg,
                                      std::span<std::uint8_t> out);
[[nodiscard]] Result<std::uint8_t> readRegister(I2cBus& bus, std::uint16_t address, std::uint8_t reg);
/// One message: reg followed by the value.
[[nodiscard]] I2cStatus writeRegister(I2cBus& bus, std::uint16_t address, std::uint8_t reg, std::uint8_t value);

/// Format "0x68".
[[nodiscard]] std::string hexByte(unsigned value);

}  // namespace facelight::drivers
