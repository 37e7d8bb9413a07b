#pragma once
// Telling systemd the truth (sd_notify(3), Type=notify units): READY=1 once the daemon does its job, WATCHDOG=1
// while it is healthy, STATUS= a line `systemctl status` shows, STOPPING=1 on the way out. Outside systemd
// ($NOTIFY_SOCKET unset) every call is a no-op that says so (sent() false), never an error.
//
// Threads: the supervisor (main) thread only.
#include <optional>
#include <string>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::daemon {

class SystemdNotifier {
 public:
  /// Reads $NOTIFY_SOCKET and $WATCHDOG_USEC once (sd_watchdog_enabled); the environment is left as it is.
  SystemdNotifier();
  /// True when the process runs under a notify socket.
  [[nodiscard]] bool active() const { return active_; }
  /// The watchdog period systemd expects pings within (WatchdogSec=), when it asked for them.
  [[nodiscard]] std::optional<Duration> watchdogPeriod() const { return watchdog_; }

  [[nodiscard]] Status ready(const std::string& status);
  [[nodiscard]] Status watchdog();
  [[nodiscard]] Status status(const std::string& status);
  [[nodiscard]] Status stopping();
  /// Asks systemd to restart us now (WATCHDOG=trigger): a worker failed for good.
  [[nodiscard]] Status trigger(const std::string& status);

 private:
  [[nodiscard]] Status send(const std::string& message);
  bool active_ = false;
  std::optional<Duration> watchdog_;
};

/// STATUS= text must be one line: newlines become spaces, and it is cut at 240 bytes.
[[nodiscard]] std::string statusLine(const std::string& text);

}  // namespace facelight::daemon
