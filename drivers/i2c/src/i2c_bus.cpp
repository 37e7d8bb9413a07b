#include "facelight/drivers/i2c_bus.hpp"

#include <array>
#include <cstdio>

namespace facelight::drivers {

std::string_view toString(I2cFault f) {
  switch (f) {
    case I2cFault::None: return "ok";
    case I2cFault::Nack: return "NACK";
    case I2cFault::ArbitrationLost: return "arbitration lost";
    case I2cFault::Timeout: return "timeout";
    case I2cFault::BusError: return "bus error";
    case I2cFault::Unsupported: return "unsupported";
    case I2cFault::Device: return "device error";
  }
  return "unknown";
}

void countFailure(I2cStats& stats, I2cFault fault) {
  ++stats.failures;
  switch (fault) {
    case I2cFault::Nack: ++stats.nacks; break;
    case I2cFault::ArbitrationLost: ++stats.arbitrationLosses; break;
    case I2cFault::Timeout: ++stats.timeouts; break;
    case I2cFault::BusError: ++stats.busErrors; break;
    default: break;
  }
}

std::string hexByte(unsigned value) {
  std::array<char, 8> buf{};
  std::snprintf(buf.data(), buf.size(), "0x%02x", value & 0xffu);
  return buf.data();
}

I2cStatus readRegisters(I2cBus& bus, std::uint16_t address, std::uint8_t reg, std::span<std::uint8_t> out) {
  std::uint8_t r = reg;
  std::array<I2cMessage, 2> msgs{I2cMessage{address, false, std::span<std::uint8_t>(&r, 1)},
                                 I2cMessage{address, true, out}};
  return bus.transfer(msgs);
}

Result<std::uint8_t> readRegister(I2cBus& bus, std::uint16_t address, std::uint8_t reg) {
  std::uint8_t v = 0;
  const I2cStatus s = readRegisters(bus, address, reg, std::span<std::uint8_t>(&v, 1));
  if (!s) return s.error();
  return v;
}

I2cStatus writeRegister(I2cBus& bus, std::uint16_t address, std::uint8_t reg, std::uint8_t value) {
  std::array<std::uint8_t, 2> buf{reg, value};
  std::array<I2cMessage, 1> msgs{I2cMessage{address, false, buf}};
  return bus.transfer(msgs);
}

}  // namespace facelight::drivers
