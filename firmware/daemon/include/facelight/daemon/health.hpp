#pragma once
// The daemon's health (DESIGN.md §4): every long-lived worker beats once per loop turn — also when its source
// timed out, so a beat says "the loop runs", not "data flows" (data freshness is reported beside it). The
// supervisor pings systemd's watchdog only while every started worker's beat is fresh; a worker that hangs inside
// a driver call stops the pings and systemd restarts the unit.
//
// Threads: Heartbeats is thread-safe (any worker beats, the supervisor and the diagnostics thread read); judge()
// is pure.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/sync.hpp"

namespace facelight::daemon {

struct WorkerBeat {
  std::string name;
  bool started = false;     ///< beaten at least once
  bool finished = false;    ///< the worker left its loop on purpose (a replay ended): not stale, not running
  bool failed = false;      ///< the worker left its loop because its source failed for good: unhealthy at once
  Timestamp last;           ///< CLOCK_MONOTONIC of the newest beat
  std::uint64_t beats = 0;  ///< loop turns
  std::uint64_t items = 0;  ///< frames / samples / estimates the worker handled
  std::string state;        ///< one word of the worker's own: "streaming", "no-face", "disconnected", ...
};

class Heartbeats {
 public:
  /// Registers a worker (before the threads start); returns its id.
  std::size_t add(std::string name);
  void beat(std::size_t id, Timestamp now, std::uint64_t newItems = 0);
  void setState(std::size_t id, std::string state);
  void finish(std::size_t id, Timestamp now);
  void fail(std::size_t id, std::string state);
  [[nodiscard]] std::vector<WorkerBeat> snapshot() const;

 private:
  mutable Mutex mutex_;
  std::vector<WorkerBeat> workers_ FL_GUARDED_BY(mutex_);
};

struct HealthVerdict {
  bool healthy = false;            ///< every worker started (or finished) and none is stale
  std::vector<std::string> stale;  ///< workers that failed, whose newest beat is older than maxAge, or never beat
  std::string status;              ///< one line for systemd's STATUS= ("front 30 items, estimate 12 …; stale: imu")
};

/// Pure: the verdict at `now` for beats that must be younger than `maxAge` (> 0).
[[nodiscard]] HealthVerdict judge(const std::vector<WorkerBeat>& workers, Timestamp now, Duration maxAge);

}  // namespace facelight::daemon
