#include "facelight/drivers/linux_i2c_bus.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace facelight::drivers {

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.release();
  }
  return *this;
}

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) ::close(fd_);
}

I2cFault faultFromErrno(int err) {
  switch (err) {
    case ENXIO:
    case EREMOTEIO: return I2cFault::Nack;
    case EAGAIN: return I2cFault::ArbitrationLost;
    case ETIMEDOUT: return I2cFault::Timeout;
    case EPROTO:
    case EIO:
    case EBADMSG: return I2cFault::BusError;
    case EOPNOTSUPP:
    case EINVAL: return I2cFault::Unsupported;
    default: return I2cFault::Device;
  }
}

Result<std::unique_ptr<LinuxI2cBus>> LinuxI2cBus::open(const LinuxI2cOptions& options) {
  if (options.adapterTimeout_ms <= 0) {
    return makeError("i2c: " + options.device + ": adapterTimeout_ms must be > 0, got " +
                     std::to_string(options.adapterTimeout_ms));
  }
  UniqueFd fd(::open(options.device.c_str(), O_RDWR | O_CLOEXEC));
  if (!fd.valid()) {
    const int err = errno;
    return makeError("i2c: cannot open " + options.device + ": " + std::strerror(err) +
                     (err == ENOENT ? " (is the i2c-dev module loaded and the bus enabled?)" : ""));
  }
  unsigned long funcs = 0;
  if (::ioctl(fd.get(), I2C_FUNCS, &funcs) < 0) {
    return makeError("i2c: " + options.device + ": I2C_FUNCS failed: " + std::strerror(errno));
  }
  if ((funcs & I2C_FUNC_I2C) == 0) {
    return makeError("i2c: " + options.device + ": adapter does not support plain I2C transfers (I2C_RDWR)");
  }
  // The kernel's retries would hide faults from our counters; the policy lives in RetryingI2cBus.
  if (::ioctl(fd.get(), I2C_RETRIES, 0UL) < 0) {
    return makeError("i2c: " + options.device + ": I2C_RETRIES failed: " + std::strerror(errno));
  }
  const unsigned long timeoutTicks = static_cast<unsigned long>((options.adapterTimeout_ms + 9) / 10);
  if (::ioctl(fd.get(), I2C_TIMEOUT, timeoutTicks) < 0) {
    return makeError("i2c: " + options.device + ": I2C_TIMEOUT failed: " + std::strerror(errno));
  }
  return std::unique_ptr<LinuxI2cBus>(new LinuxI2cBus(std::move(fd), options.device));
}

I2cStatus LinuxI2cBus::transfer(std::span<I2cMessage> messages) {
  ++stats_.transfers;
  if (messages.empty() || messages.size() > I2C_RDWR_IOCTL_MAX_MSGS) {
    ++stats_.failures;
    return {I2cFault::Unsupported,
            makeError("i2c: " + device_ + ": a transfer needs 1.." + std::to_string(I2C_RDWR_IOCTL_MAX_MSGS) +
                      " messages, got " + std::to_string(messages.size()))};
  }
  std::vector<i2c_msg> msgs(messages.size());
  for (std::size_t i = 0; i < messages.size(); ++i) {
    msgs[i].addr = messages[i].address;
    msgs[i].flags = messages[i].read ? I2C_M_RD : 0;
    msgs[i].len = static_cast<__u16>(messages[i].data.size());
    msgs[i].buf = messages[i].data.data();
  }
  i2c_rdwr_ioctl_data data{msgs.data(), static_cast<__u32>(msgs.size())};
  const int rc = ::ioctl(fd_.get(), I2C_RDWR, &data);
  if (rc == static_cast<int>(msgs.size())) return {};
  const int err = rc < 0 ? errno : EIO;
  const I2cFault fault = rc < 0 ? faultFromErrno(err) : I2cFault::BusError;
  countFailure(stats_, fault);
  const std::string reason =
      rc < 0 ? std::string(std::strerror(err))
             : "short transfer (" + std::to_string(rc) + " of " + std::to_string(msgs.size()) + " messages)";
  return {fault, makeError("i2c: " + device_ + " addr " + hexByte(messages[0].address) + ": " +
                           std::string(toString(fault)) + ": " + reason)};
}

}  // namespace facelight::drivers
