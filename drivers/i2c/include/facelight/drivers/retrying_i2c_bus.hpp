#pragma once
// Retry with exponential back-off around any I2cBus. Transient faults (NACK, arbitration loss, timeout, bus
// error) are retried up to `maxAttempts` in total; the back-off doubles from `initialBackoff` up to `maxBackoff`,
// and the whole transfer gives up once `deadline` has passed (so a stalled bus cannot hold the IMU thread).
// Permanent faults (unsupported, device gone) return at once. The final error names the attempts made.
// Thread safety: one thread at a time.
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/i2c_bus.hpp"

namespace facelight::drivers {

struct I2cRetryPolicy {
  int maxAttempts = 4;
  Duration initialBackoff = std::chrono::microseconds(200);
  Duration maxBackoff = std::chrono::milliseconds(5);
  Duration deadline = std::chrono::milliseconds(30);  ///< from the first attempt
};

[[nodiscard]] Status validate(const I2cRetryPolicy& policy);

class RetryingI2cBus final : public I2cBus {
 public:
  /// `inner` and `clock` are borrowed and must outlive this object. The policy must be valid (see validate()).
  RetryingI2cBus(I2cBus& inner, Clock& clock, I2cRetryPolicy policy = {})
      : inner_(inner), clock_(clock), policy_(policy) {}
  [[nodiscard]] I2cStatus transfer(std::span<I2cMessage> messages) override;
  [[nodiscard]] std::string name() const override { return inner_.name(); }
  [[nodiscard]] I2cStats stats() const override;

 private:
  I2cBus& inner_;
  Clock& clock_;
  I2cRetryPolicy policy_;
  std::uint64_t retries_ = 0;
  std::uint64_t failures_ = 0;
};

}  // namespace facelight::drivers
