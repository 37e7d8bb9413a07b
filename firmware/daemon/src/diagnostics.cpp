#include "facelight/daemon/diagnostics.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>

#include "facelight/daemon/json_text.hpp"
#include "facelight/drivers/frame_source.hpp"  // monotonicNow

namespace facelight::daemon {
namespace {

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

Result<sockaddr_un> addressOf(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(a.sun_path))
    return makeError("diagnostics socket '" + path + "': the path must have 1.." +
                     std::to_string(sizeof(a.sun_path) - 1) + " bytes");
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}

int msLeft(Timestamp deadline, Timestamp now) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
  return ms <= 0 ? 0 : static_cast<int>(ms);
}

// Writes all of `text` before `deadline`; false on a peer that went away or stopped reading.
bool writeAll(int fd, std::string_view text, Timestamp deadline) {
  while (!text.empty()) {
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, msLeft(deadline, drivers::monotonicNow()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    const ssize_t n = ::send(fd, text.data(), text.size(), MSG_NOSIGNAL);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return false;
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

std::string errorJson(const std::string& message) { return dumpJson(nlohmann::json{{"error", message}}); }

}  // namespace

Result<std::unique_ptr<DiagnosticsServer>> DiagnosticsServer::open(const std::string& path, Handler handler,
                                                                   Duration requestDeadline) {
  auto addr = addressOf(path);
  if (!addr) return addr.error();
  if (!handler) return makeError("diagnostics socket '" + path + "': no handler");
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      return makeError("diagnostics socket '" + path + "': a file that is not a socket is in the way (not removed)");
    // Only a socket nobody listens on is stale (left by a daemon that did not shut down cleanly). A live one is
    // another daemon's: taking it would cut that daemon's clients off, and unlinking it at our exit would leave the
    // path empty. A non-blocking connect answers at once: 0 or EAGAIN (its backlog is full) is a listener,
    // ECONNREFUSED a stale socket, ENOENT one removed meanwhile; anything else we cannot judge, so it stays.
    drivers::UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!probe.valid()) return makeError(errnoText("diagnostics socket '" + path + "': socket"));
    const bool answered = ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) == 0;
    const int err = errno;
    if (answered || err == EAGAIN || err == EINPROGRESS)
      return makeError("diagnostics socket '" + path + "': another facelightd is listening on " + path +
                       " (not taken; give this one another --socket)");
    if (err == ECONNREFUSED)
      ::unlink(path.c_str());
    else if (err != ENOENT)
      return makeError("diagnostics socket '" + path + "': cannot tell whether anyone listens on it (connect: " +
                       std::strerror(err) + "; not removed)");
  }
  drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return makeError(errnoText("diagnostics socket '" + path + "': socket"));
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) != 0)
    return makeError(errnoText("diagnostics socket '" + path + "': bind"));
  // What we created, so that the destructor unlinks the path only while it still is this socket.
  struct stat made {};
  if (::lstat(path.c_str(), &made) != 0) return makeError(errnoText("diagnostics socket '" + path + "': stat"));
  if (::chmod(path.c_str(), 0660) != 0) {
    const std::string e = errnoText("diagnostics socket '" + path + "': chmod");
    ::unlink(path.c_str());
    return makeError(e);
  }
  if (::listen(fd.get(), 8) != 0) {
    const std::string e = errnoText("diagnostics socket '" + path + "': listen");
    ::unlink(path.c_str());
    return makeError(e);
  }
  drivers::UniqueFd wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!wake.valid()) {
    const std::string e = errnoText("diagnostics socket: eventfd");
    ::unlink(path.c_str());
    return makeError(e);
  }
  return std::unique_ptr<DiagnosticsServer>(new DiagnosticsServer(path, std::move(handler), requestDeadline,
                                                                  std::move(fd), std::move(wake),
                                                                  SocketIdentity{made.st_dev, made.st_ino}));
}

DiagnosticsServer::~DiagnosticsServer() {
  // Unlinked only if the path is still our socket: another daemon may have replaced it after ours was removed.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == made_.dev && st.st_ino == made_.ino)
    ::unlink(path_.c_str());
}

void DiagnosticsServer::stop() {
  const std::uint64_t one = 1;
  // A full eventfd counter (it cannot be, at 2^64 − 2) is the only failure; the poll sees it readable either way.
  [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
}

std::uint64_t DiagnosticsServer::serve() {
  std::uint64_t answered = 0;
  for (;;) {
    pollfd p[2] = {{listen_.get(), POLLIN, 0}, {wake_.get(), POLLIN, 0}};
    const int r = ::poll(p, 2, -1);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 || (p[1].revents & POLLIN)) return answered;
    if (!(p[0].revents & POLLIN)) continue;
    drivers::UniqueFd client(::accept4(listen_.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
    if (!client.valid()) continue;  // the client gave up between poll and accept
    answer(client.get());
    ++answered;
  }
}

void DiagnosticsServer::answer(int client) {
  const Timestamp deadline = drivers::monotonicNow() + deadline_;
  std::string request;
  char buf[256];
  bool complete = false;
  while (!complete && request.size() <= kMaxRequest) {
    pollfd p[2] = {{client, POLLIN, 0}, {wake_.get(), POLLIN, 0}};
    const int r = ::poll(p, 2, msLeft(deadline, drivers::monotonicNow()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0 || (p[1].revents & POLLIN)) return;  // deadline passed or shutting down: drop the client
    const ssize_t n = ::recv(client, buf, sizeof buf, 0);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) break;  // the peer closed: what it sent is the request
    request.append(buf, static_cast<std::size_t>(n));
    if (const auto nl = request.find('\n'); nl != std::string::npos) {
      request.resize(nl);
      complete = true;
    }
  }
  std::string reply;
  if (request.size() > kMaxRequest)
    reply = errorJson("request longer than " + std::to_string(kMaxRequest) + " bytes");
  else if (!complete && request.empty())
    reply = errorJson("empty request");
  else {
    if (!request.empty() && request.back() == '\r') request.pop_back();
    try {
      reply = handler_(request);
    } catch (const std::exception& e) {  // a handler bug must not take the daemon down with it
      reply = errorJson(std::string("internal error: ") + e.what());
    }
  }
  reply += '\n';
  // The answer gets its own deadline: a request that waits (snapshot: for the next frame) must not spend the
  // client's time to read the request in.
  writeAll(client, reply, drivers::monotonicNow() + deadline_);
}

Result<std::string> diagnosticsRequest(const std::string& path, std::string_view request, Duration timeout) {
  auto addr = addressOf(path);
  if (!addr) return addr.error();
  if (request.find('\n') != std::string_view::npos) return makeError("a diagnostics request is one line");
  drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return makeError(errnoText("socket"));
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) != 0)
    return makeError(errnoText("cannot reach facelightd at '" + path + "' (is it running?)"));
  const Timestamp deadline = drivers::monotonicNow() + timeout;
  std::string line(request);
  line += '\n';
  if (!writeAll(fd.get(), line, deadline)) return makeError("facelightd at '" + path + "' did not take the request");
  std::string reply;
  char buf[4096];
  for (;;) {
    pollfd p{fd.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, msLeft(deadline, drivers::monotonicNow()));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return makeError("facelightd at '" + path + "' did not answer within the timeout");
    if (r < 0) return makeError(errnoText("poll"));
    const ssize_t n = ::recv(fd.get(), buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return makeError(errnoText("recv"));
    if (n == 0) break;
    reply.append(buf, static_cast<std::size_t>(n));
  }
  if (reply.empty() || reply.back() != '\n')
    return makeError("facelightd at '" + path + "' closed the connection mid-answer");
  reply.pop_back();
  return reply;
}

}  // namespace facelight::daemon
