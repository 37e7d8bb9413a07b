#include "facelight/drivers/sim_i2c_bus.hpp"

#include <cmath>

namespace facelight::drivers {

bool SimRegisterDevice::write(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return true;  // address-only write (a probe)
  pointer_ = decodePointer(bytes[0]);
  for (std::size_t i = 1; i < bytes.size(); ++i) {
    writeRegister(pointer_, bytes[i]);
    pointer_ = nextRegister(pointer_);
  }
  return true;
}

bool SimRegisterDevice::read(std::span<std::uint8_t> out) {
  beginRead();
  for (auto& b : out) {
    b = readRegister(pointer_);
    pointer_ = nextRegister(pointer_);
  }
  return true;
}

I2cStatus SimI2cBus::fail(I2cFault fault, std::uint16_t address, const std::string& why) {
  countFailure(stats_, fault);
  return {fault, makeError("i2c: sim-i2c addr " + hexByte(address) + ": " + std::string(toString(fault)) + ": " + why)};
}

I2cStatus SimI2cBus::transfer(std::span<I2cMessage> messages) {
  ++stats_.transfers;
  if (messages.empty()) return fail(I2cFault::Unsupported, 0, "empty transfer");
  const std::uint16_t first = messages[0].address;

  // Bus time: START + address + data bytes, 9 clocks per byte.
  std::size_t bytes = 0;
  for (const auto& m : messages) bytes += 1 + m.data.size();
  clock_.advance(std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(9.0 * bytes / busClock_Hz_ * 1e9))));

  if (stallCount_ > 0) {
    --stallCount_;
    if (stall_ > adapterTimeout_) {
      clock_.advance(adapterTimeout_);
      return fail(I2cFault::Timeout, first, "slave held SCL low (simulated stall)");
    }
    clock_.advance(stall_);
  }
  if (auto it = scripted_.find(first); it != scripted_.end() && it->second.count > 0) {
    --it->second.count;
    return fail(it->second.fault, first, "injected fault");
  }
  if (randomFaultProbability_ > 0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (u(rng_) < randomFaultProbability_) {
      static constexpr I2cFault kinds[] = {I2cFault::Nack, I2cFault::ArbitrationLost, I2cFault::Timeout};
      std::uniform_int_distribution<int> k(0, 2);
      return fail(kinds[k(rng_)], first, "random injected fault");
    }
  }
  for (auto& m : messages) {
    auto it = devices_.find(m.address);
    if (it == devices_.end() || !it->second->present()) return fail(I2cFault::Nack, m.address, "no device answers");
    const bool ok = m.read ? it->second->read(m.data) : it->second->write(m.data);
    if (!ok) return fail(I2cFault::Nack, m.address, "device NACKed the data");
  }
  return {};
}

}  // namespace facelight::drivers
