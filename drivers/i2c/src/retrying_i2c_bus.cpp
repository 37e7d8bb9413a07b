#include "facelight/drivers/retrying_i2c_bus.hpp"

#include <algorithm>

namespace facelight::drivers {

Status validate(const I2cRetryPolicy& p) {
  if (p.maxAttempts < 1) return makeError("i2c retry policy: maxAttempts must be >= 1");
  if (p.initialBackoff < Duration::zero() || p.maxBackoff < p.initialBackoff) {
    return makeError("i2c retry policy: need 0 <= initialBackoff <= maxBackoff");
  }
  if (p.deadline <= Duration::zero()) return makeError("i2c retry policy: deadline must be > 0");
  return {};
}

I2cStatus RetryingI2cBus::transfer(std::span<I2cMessage> messages) {
  const Timestamp start = clock_.now();
  Duration backoff = policy_.initialBackoff;
  I2cStatus last;
  for (int attempt = 1;; ++attempt) {
    last = inner_.transfer(messages);
    if (last.ok()) return last;
    if (!isTransient(last.fault())) break;
    if (attempt >= policy_.maxAttempts) break;
    if (clock_.now() - start + backoff > policy_.deadline) break;
    ++retries_;
    clock_.sleepFor(backoff);
    backoff = std::min(policy_.maxBackoff, backoff * 2);
  }
  ++failures_;
  const auto elapsed_us = std::chrono::duration_cast<std::chrono::microseconds>(clock_.now() - start).count();
  return {last.fault(), makeError(last.error().message + " (gave up after " + std::to_string(elapsed_us) + " us)")};
}

I2cStats RetryingI2cBus::stats() const {
  I2cStats s = inner_.stats();
  s.retries += retries_;
  s.failures = failures_;
  return s;
}

}  // namespace facelight::drivers
