#pragma once
// A depth-1 mailbox (DESIGN.md §4): the producer replaces what is there and the replaced value is counted as
// dropped; the consumer takes the newest. Never an unbounded queue. Any thread may put/take.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <utility>

#include "facelight/core/sync.hpp"

namespace facelight::drivers {

template <class T>
class LatestMailbox {
 public:
  void put(T value) {
    {
      Lock lock(mutex_);
      if (slot_) ++dropped_;
      slot_ = std::move(value);
    }
    cv_.notifyAll();
  }
  /// Waits up to `timeout` for a value; takes it (the slot is empty afterwards). `held`, when given, is incremented
  /// in the same critical section as a value is taken, so a watcher that reads pending() and then `*held` never
  /// finds a value in neither place; the taker decrements it when it is done with the value.
  [[nodiscard]] std::optional<T> take(std::chrono::milliseconds timeout, std::atomic<int>* held = nullptr) {
    Lock lock(mutex_);
    if (!cv_.waitFor(lock, timeout, [&]() FL_REQUIRES(mutex_) { return slot_.has_value() || closed_; }))
      return std::nullopt;
    std::optional<T> out = std::move(slot_);
    slot_.reset();
    if (out && held) held->fetch_add(1);
    lock.unlock();
    cv_.notifyAll();  // a producer may wait for the slot to empty (waitUntilEmpty)
    return out;
  }
  /// Waits up to `timeout` until the slot is empty (or closed): a lossless producer (a recording replayed as fast
  /// as possible) calls this before put(), so nothing is dropped. True when empty.
  [[nodiscard]] bool waitUntilEmpty(std::chrono::milliseconds timeout) {
    Lock lock(mutex_);
    return cv_.waitFor(lock, timeout, [&]() FL_REQUIRES(mutex_) { return !slot_.has_value() || closed_; }) &&
           !slot_.has_value();
  }
  /// Wakes every waiter (shutdown).
  void close() {
    {
      Lock lock(mutex_);
      closed_ = true;
    }
    cv_.notifyAll();
  }
  /// True while a value waits in the slot.
  [[nodiscard]] bool pending() const {
    Lock lock(mutex_);
    return slot_.has_value();
  }
  [[nodiscard]] std::uint64_t dropped() const {
    Lock lock(mutex_);
    return dropped_;
  }

 private:
  mutable Mutex mutex_;
  CondVar cv_;
  std::optional<T> slot_ FL_GUARDED_BY(mutex_);
  std::uint64_t dropped_ FL_GUARDED_BY(mutex_) = 0;
  bool closed_ FL_GUARDED_BY(mutex_) = false;
};

}  // namespace facelight::drivers
