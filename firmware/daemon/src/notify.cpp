#include "facelight/daemon/notify.hpp"

#include <systemd/sd-daemon.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace facelight::daemon {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  active_ = socket != nullptr && socket[0] != '\0';
  std::uint64_t usec = 0;
  if (active_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

std::string statusLine(const std::string& text) {
  std::string out = text.substr(0, 240);
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out;
}

Status SystemdNotifier::send(const std::string& message) {
  if (!active_) return {};
  const int r = sd_notify(0, message.c_str());
  if (r < 0) return makeError("sd_notify(" + message.substr(0, message.find('\n')) + "): " + std::strerror(-r));
  return {};
}

Status SystemdNotifier::ready(const std::string& status) { return send("READY=1\nSTATUS=" + statusLine(status)); }
Status SystemdNotifier::watchdog() { return send("WATCHDOG=1"); }
Status SystemdNotifier::status(const std::string& status) { return send("STATUS=" + statusLine(status)); }
Status SystemdNotifier::stopping() { return send("STOPPING=1"); }
Status SystemdNotifier::trigger(const std::string& status) {
  return send("WATCHDOG=trigger\nSTATUS=" + statusLine(status));
}

}  // namespace facelight::daemon
