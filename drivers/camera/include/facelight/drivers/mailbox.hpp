#pragma once
// A depth-1 mailbox (DESIGN.md §4): the producer replaces what is there and the replaced value is counted as
// dropped; the consumer takes the newest. Never an unbounded queue. Any thread may put/take.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace facelight::drivers {

template <class T>
class LatestMailbox {
 public:
  void put(T value) {
    {
      std::lock_guard lock(mutex_);
      if (slot_) ++dropped_;
      slot_ = std::move(value);
    }
    cv_.notify_all();
  }
  /// Waits up to `timeout` for a value; takes it (the slot is empty afterwards).
  [[nodiscard]] std::optional<T> take(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return slot_.has_value() || closed_; })) return std::nullopt;
    std::optional<T> out = std::move(slot_);
    slot_.reset();
    lock.unlock();
    cv_.notify_all();  // a producer may wait for the slot to empty (waitUntilEmpty)
    return out;
  }
  /// Waits up to `timeout` until the slot is empty (or closed): a lossless producer (a recording replayed as fast
  /// as possible) calls this before put(), so nothing is dropped. True when empty.
  [[nodiscard]] bool waitUntilEmpty(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return !slot_.has_value() || closed_; }) && !slot_.has_value();
  }
  /// Wakes every waiter (shutdown).
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  /// True while a value waits in the slot.
  [[nodiscard]] bool pending() const {
    std::lock_guard lock(mutex_);
    return slot_.has_value();
  }
  [[nodiscard]] std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<T> slot_;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace facelight::drivers
