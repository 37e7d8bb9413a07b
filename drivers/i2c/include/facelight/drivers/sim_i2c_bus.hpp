#pragma once
// A simulated I2C bus: register-level chip models attached at addresses, and fault injection (NACK, arbitration
// loss, timeouts, bus stalls that cost simulated time, random faults with a fixed seed). The chip drivers run
// unchanged on it. Thread safety: one thread at a time.
#include <cstdint>
#include <map>
#include <random>
#include <span>
#include <string>

#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/i2c_bus.hpp"

namespace facelight::drivers {

/// A device model. Return false to NACK (e.g. the device is powered down or hidden behind a bypass switch).
class SimI2cDevice {
 public:
  virtual ~SimI2cDevice() = default;
  /// Whether the device answers its address at all right now.
  [[nodiscard]] virtual bool present() const { return true; }
  [[nodiscard]] virtual bool write(std::span<const std::uint8_t> bytes) = 0;
  [[nodiscard]] virtual bool read(std::span<std::uint8_t> out) = 0;
};

/// The common register-file behaviour: the first written byte sets the register pointer, later bytes are
/// written from it; reads return from it; both auto-increment by nextRegister().
class SimRegisterDevice : public SimI2cDevice {
 public:
  [[nodiscard]] bool write(std::span<const std::uint8_t> bytes) override;
  [[nodiscard]] bool read(std::span<std::uint8_t> out) override;

 protected:
  [[nodiscard]] virtual std::uint8_t readRegister(std::uint8_t reg) = 0;
  virtual void writeRegister(std::uint8_t reg, std::uint8_t value) = 0;
  /// Called at the start of each read message (latch a sample so a burst read is coherent).
  virtual void beginRead() {}
  /// The register after `reg` in a burst; default: reg + 1.
  [[nodiscard]] virtual std::uint8_t nextRegister(std::uint8_t reg) const { return static_cast<std::uint8_t>(reg + 1); }
  /// Register address written by the host is `pointer`; a chip may strip a flag bit (LIS3MDL).
  [[nodiscard]] virtual std::uint8_t decodePointer(std::uint8_t pointer) { return pointer; }
  std::uint8_t pointer_ = 0;
};

class SimI2cBus final : public I2cBus {
 public:
  /// `clock` is borrowed: stalls and the per-byte bus time (at `busClock_Hz`) advance it.
  explicit SimI2cBus(ManualClock& clock, double busClock_Hz = 400e3) : clock_(clock), busClock_Hz_(busClock_Hz) {}

  /// Borrowed; the device must outlive the bus.
  void attach(std::uint16_t address, SimI2cDevice& device) { devices_[address] = &device; }
  void detach(std::uint16_t address) { devices_.erase(address); }

  // ---- fault injection ----
  /// The next `count` transfers addressed to `address` fail with `fault`.
  void failNext(std::uint16_t address, I2cFault fault, int count = 1) { scripted_[address] = {fault, count}; }
  /// The next `count` transfers hold SCL low for `stall` (clock stretching); if the stall exceeds the adapter
  /// timeout the transfer fails with Timeout after `adapterTimeout`, as the kernel would.
  void stallNext(Duration stall, int count = 1) {
    stall_ = stall;
    stallCount_ = count;
  }
  void setAdapterTimeout(Duration t) { adapterTimeout_ = t; }
  /// Each transfer fails with probability p (uniformly NACK / arbitration / timeout), from a fixed seed.
  void setRandomFaults(double probability, std::uint32_t seed) {
    randomFaultProbability_ = probability;
    rng_.seed(seed);
  }

  [[nodiscard]] I2cStatus transfer(std::span<I2cMessage> messages) override;
  [[nodiscard]] std::string name() const override { return "sim-i2c"; }
  [[nodiscard]] I2cStats stats() const override { return stats_; }

 private:
  I2cStatus fail(I2cFault fault, std::uint16_t address, const std::string& why);
  struct Scripted {
    I2cFault fault = I2cFault::None;
    int count = 0;
  };
  ManualClock& clock_;
  double busClock_Hz_;
  std::map<std::uint16_t, SimI2cDevice*> devices_;
  std::map<std::uint16_t, Scripted> scripted_;
  Duration stall_{0};
  int stallCount_ = 0;
  Duration adapterTimeout_ = std::chrono::milliseconds(20);
  double randomFaultProbability_ = 0;
  std::mt19937 rng_{1};
  I2cStats stats_;
};

}  // namespace facelight::drivers
