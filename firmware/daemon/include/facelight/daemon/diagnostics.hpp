#pragma once
// The diagnostics socket field staff reach over SSH (`facelightctl status`): an AF_UNIX stream socket in the
// daemon's runtime directory. Protocol: the client writes one request line (at most kMaxRequest bytes, ending in
// '\n'), the server answers with one JSON document and a '\n', then closes.
//
// Serving: one event loop polls the listening socket, a stop eventfd and every open connection (all non-blocking),
// so clients are served concurrently and none waits behind another. Each connection has its own deadline: the
// request line must arrive within `requestDeadline` of the accept, and the answer must be taken within
// `requestDeadline` of its being ready; a connection past its deadline is closed without an answer. At most
// `maxConnections` are open: a new one over the cap drops the oldest that has sent nothing yet (else the oldest
// still sending its line; else the newcomer is refused), logged. So no number of silent clients delays an honest one
// beyond its own deadline.
//
// Threads: serve() runs on the one diagnostics thread; stop() may be called from any thread (it writes an eventfd
// the serving poll() watches). Requests `answersAtOnce` accepts (by default ping, status, light) are answered on the
// diagnostics thread as they arrive; any other (snapshot, which waits for frames; record, which waits for the disk)
// runs on one of at most `maxWorkers` worker threads, queued while all are busy, so a slow request never stalls a
// quick one. The handler must therefore be safe to call from several threads at once. serve() returns once the
// requests running on workers have finished (those still queued are dropped).
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/drivers/linux_i2c_bus.hpp"  // UniqueFd

namespace facelight::daemon {

inline constexpr std::size_t kMaxRequest = 1024;

/// The protocol's framing without the socket: what the bytes a client has sent so far amount to (`peerClosed`: it
/// shut its side, so they are all it will send). The server's read loop is this over recv(); `searchFrom` is where a
/// '\n' may first be (the bytes before it were scanned already). Pure, for the fuzzer (tests/fuzz).
struct RequestScan {
  enum class Kind : std::uint8_t {
    Incomplete,  ///< no '\n' yet and at most kMaxRequest bytes: wait for more
    Line,        ///< a request: `line`, without its '\n' (and a '\r' before it)
    TooLong,     ///< more than kMaxRequest bytes before the '\n' (or the end)
    Empty,       ///< the peer closed without sending anything
  };
  Kind kind = Kind::Incomplete;
  std::string line;
};
[[nodiscard]] RequestScan scanRequest(std::string_view received, bool peerClosed, std::size_t searchFrom = 0);
/// The server's own answer to a request it does not pass to the handler (TooLong, Empty).
[[nodiscard]] std::string requestErrorJson(RequestScan::Kind kind);

/// ping, status and light: what the daemon answers without waiting.
[[nodiscard]] bool isQuickDiagnosticsRequest(std::string_view request);

struct DiagnosticsOptions {
  Duration requestDeadline = std::chrono::seconds(1);  ///< accept → full line; and answer ready → answer taken
  std::size_t maxConnections = 64;                     ///< open at once (≥ 1)
  std::size_t maxWorkers = 4;                          ///< threads for requests not answered at once (≥ 1)
  /// True for a request the handler answers at once (run on the diagnostics thread); empty: the quick ones above.
  std::function<bool(std::string_view request)> answersAtOnce;
  /// One line per event worth the journal (a connection dropped over the cap); empty: stderr, "facelightd: ...".
  std::function<void(const std::string& line)> log;
  /// Who may ask (SO_PEERCRED at accept): root, the daemon's own user, and members of this group (primary or
  /// supplementary; none when it does not exist). Anyone else is answered {"error": "permission denied: ..."} and
  /// named in the journal. Empty: no check beyond the socket's file mode.
  std::string group = "facelight";
  bool checkPeer = true;
};

/// Whether the peer with these credentials may ask (the rule of DiagnosticsOptions::group); why not, if not.
[[nodiscard]] std::optional<std::string> peerRefusal(unsigned uid, unsigned gid, const std::string& group);

class DiagnosticsServer {
 public:
  /// Answers one request line (without its '\n'); returns the JSON text to send.
  using Handler = std::function<std::string(std::string_view request)>;

  /// Binds and listens at `path`. A stale socket left there by a crashed daemon (nobody answers a connect) is
  /// replaced; a socket someone listens on is another daemon's and an error ("another facelightd is listening on
  /// P"), as is any other kind of file (neither is ever deleted). The socket's mode is 0660: the unit's group may ask.
  [[nodiscard]] static Result<std::unique_ptr<DiagnosticsServer>> open(
      const std::string& path, Handler handler, Duration requestDeadline = std::chrono::seconds(1));
  [[nodiscard]] static Result<std::unique_ptr<DiagnosticsServer>> open(const std::string& path, Handler handler,
                                                                       DiagnosticsOptions options);
  ~DiagnosticsServer();  ///< closes the socket; unlinks the path if it still is the socket this server made
  DiagnosticsServer(const DiagnosticsServer&) = delete;
  DiagnosticsServer& operator=(const DiagnosticsServer&) = delete;

  /// Serves until stop(). Returns the number of answers written in full.
  std::uint64_t serve();
  void stop();
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  struct SocketIdentity {
    dev_t dev;
    ino_t ino;
  };
  DiagnosticsServer(std::string path, Handler handler, DiagnosticsOptions options, drivers::UniqueFd listen,
                    drivers::UniqueFd wake, drivers::UniqueFd done, SocketIdentity made)
      : path_(std::move(path)),
        handler_(std::move(handler)),
        options_(std::move(options)),
        listen_(std::move(listen)),
        wake_(std::move(wake)),
        done_(std::move(done)),
        made_(made) {}
  std::string path_;
  Handler handler_;
  DiagnosticsOptions options_;
  drivers::UniqueFd listen_;
  drivers::UniqueFd wake_;  ///< eventfd: stop() makes it readable
  drivers::UniqueFd done_;  ///< eventfd: a worker finished a request
  SocketIdentity made_;     ///< the socket file bind() made (st_dev, st_ino)
};

/// The client side (facelightctl, tests): sends `request` + '\n', returns the answer without its '\n'. `timeout`
/// bounds the whole exchange: the connect (a server whose backlog is full is retried until then), the write and the
/// read each get what is left of it.
[[nodiscard]] Result<std::string> diagnosticsRequest(const std::string& path, std::string_view request,
                                                     Duration timeout = std::chrono::seconds(5));

}  // namespace facelight::daemon
