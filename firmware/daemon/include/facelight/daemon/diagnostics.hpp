#pragma once
// The diagnostics socket field staff reach over SSH (`facelightctl status`): an AF_UNIX stream socket in the
// daemon's runtime directory. Protocol: the client writes one request line (at most kMaxRequest bytes, ending in
// '\n'), the server answers with one JSON document and a '\n', then closes. Requests are served one at a time,
// each bounded by a deadline, so a client that connects and says nothing costs the daemon at most that long.
//
// Threads: serve() runs on the one diagnostics thread; stop() may be called from any thread (it writes an eventfd
// the serving poll() watches). The handler runs on the diagnostics thread.
#include <sys/types.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/drivers/linux_i2c_bus.hpp"  // UniqueFd

namespace facelight::daemon {

inline constexpr std::size_t kMaxRequest = 1024;

class DiagnosticsServer {
 public:
  /// Answers one request line (without its '\n'); returns the JSON text to send.
  using Handler = std::function<std::string(std::string_view request)>;

  /// Binds and listens at `path`. A stale socket left there by a crashed daemon (nobody answers a connect) is
  /// replaced; a socket someone listens on is another daemon's and an error ("another facelightd is listening on
  /// P"), as is any other kind of file (neither is ever deleted). The socket's mode is 0660: the unit's group may ask.
  [[nodiscard]] static Result<std::unique_ptr<DiagnosticsServer>> open(
      const std::string& path, Handler handler, Duration requestDeadline = std::chrono::seconds(1));
  ~DiagnosticsServer();  ///< closes the socket; unlinks the path if it still is the socket this server made
  DiagnosticsServer(const DiagnosticsServer&) = delete;
  DiagnosticsServer& operator=(const DiagnosticsServer&) = delete;

  /// Serves until stop(). Returns the number of requests answered.
  std::uint64_t serve();
  void stop();
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  struct SocketIdentity {
    dev_t dev;
    ino_t ino;
  };
  DiagnosticsServer(std::string path, Handler handler, Duration deadline, drivers::UniqueFd listen,
                    drivers::UniqueFd wake, SocketIdentity made)
      : path_(std::move(path)),
        handler_(std::move(handler)),
        deadline_(deadline),
        listen_(std::move(listen)),
        wake_(std::move(wake)),
        made_(made) {}
  void answer(int client);
  std::string path_;
  Handler handler_;
  Duration deadline_;
  drivers::UniqueFd listen_;
  drivers::UniqueFd wake_;  ///< eventfd: stop() makes it readable
  SocketIdentity made_;     ///< the socket file bind() made (st_dev, st_ino)
};

/// The client side (facelightctl, tests): sends `request` + '\n', returns the answer without its '\n'.
[[nodiscard]] Result<std::string> diagnosticsRequest(const std::string& path, std::string_view request,
                                                     Duration timeout = std::chrono::seconds(5));

}  // namespace facelight::daemon
