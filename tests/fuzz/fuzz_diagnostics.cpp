// libFuzzer target: arbitrary bytes as what a client sends to facelightd's diagnostics socket.
//  1. The framing (daemon::scanRequest, the pure part of the server's read loop): the bytes scanned at once and
//     scanned as they would arrive in chunks (the input's first byte picks the chunk size) must agree; a line is at
//     most kMaxRequest bytes and holds no '\n'.
//  2. The JSON answers: the server's own (requestErrorJson) and a request's text put into an answer the way the
//     daemon's handler does (an unknown request quoted, cut at 64 bytes — inside a UTF-8 sequence, too — a recording
//     name as a key and a value) must dump without throwing and parse back as JSON.
//  3. The real server: the bytes sent over a connection to a DiagnosticsServer (in this process, on a socket in a
//     temporary directory, its handler answering with the request in JSON); the answer must come, be one line and
//     parse. Daemon::handleRequest itself needs the whole daemon (face model, OpenCV, dlib), too heavy for the fuzz
//     tree: its dispatch is mirrored by the handler here, not linked.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>

#include "facelight/daemon/diagnostics.hpp"
#include "facelight/daemon/json_text.hpp"

using namespace facelight;
using namespace facelight::daemon;
using nlohmann::json;

namespace {

void parses(const std::string& text) {
  if (!json::accept(text)) std::abort();
}

// The daemon's dispatch (Daemon::handleRequest) over what a request line carries, answering without state.
std::string answer(std::string_view request) {
  if (request == "ping") return dumpJson(json{{"pong", true}});
  if (request == "record" || request.starts_with("record ")) {
    const std::string_view args = request.substr(std::min<std::size_t>(7, request.size()));
    const auto word = args.substr(0, args.find(' '));
    const std::string name(word.size() < args.size() ? args.substr(word.size() + 1) : std::string_view());
    return dumpJson(json{{"recording", word == "start"}, {"file", name}, {"events", json::array({name})}});
  }
  return dumpJson(json{{"error", "unknown request '" + std::string(request.substr(0, 64)) + "'"}});
}

struct Server {
  std::filesystem::path dir;
  std::string path;
  std::unique_ptr<DiagnosticsServer> server;
  std::thread thread;
  Server() {
    char tmpl[] = "/tmp/fuzz-diag-XXXXXX";
    if (!::mkdtemp(tmpl)) std::abort();
    dir = tmpl;
    path = (dir / "s").string();
    DiagnosticsOptions o;
    o.log = [](const std::string&) {};
    auto s = DiagnosticsServer::open(path, answer, o);
    if (!s) std::abort();
    server = std::move(*s);
    thread = std::thread([this] { (void)server->serve(); });
  }
  ~Server() {
    server->stop();
    thread.join();
    server.reset();
    std::filesystem::remove_all(dir);
  }
};

Server& server() {
  static Server s;
  return s;
}

// Sends `bytes` in chunks of `chunk`, closes the sending side, and returns the answer ("" if none came).
std::string exchange(std::string_view bytes, std::size_t chunk) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) std::abort();
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, server().path.c_str(), sizeof a.sun_path - 1);
  // libFuzzer's -timeout alarm (SIGALRM) interrupts the calls here: each is retried on EINTR.
  int rc;
  do rc = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  while (rc != 0 && errno == EINTR);
  if (rc != 0) std::abort();
  for (std::size_t at = 0; at < bytes.size();) {
    const ssize_t n = ::send(fd, bytes.data() + at, std::min(chunk, bytes.size() - at), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // answered (too long) and closed
    at += static_cast<std::size_t>(n);
  }
  ::shutdown(fd, SHUT_WR);
  std::string out;
  char buf[4096];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    const int r = ::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(0, left.count())));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {  // the server must answer (or close) well within its 1-s deadlines
      std::fprintf(stderr, "fuzz_diagnostics: no answer within 5 s (poll: %d)\n", r);
      std::abort();
    }
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);

  // 1. framing, at once and in chunks
  const RequestScan closed = scanRequest(bytes, true);
  if (closed.kind == RequestScan::Kind::Incomplete) std::abort();  // a closed peer's bytes are always an answer
  std::string received;
  RequestScan inc;
  for (std::size_t at = 0; at < bytes.size() && inc.kind == RequestScan::Kind::Incomplete; at += chunk) {
    const std::size_t before = received.size();
    received.append(bytes.substr(at, chunk));
    inc = scanRequest(received, false, before);
    const RequestScan whole = scanRequest(received, false);
    if (whole.kind != inc.kind || whole.line != inc.line) std::abort();
  }
  if (inc.kind == RequestScan::Kind::Incomplete) inc = scanRequest(received, true);
  if (inc.kind != closed.kind || inc.line != closed.line) std::abort();
  if (closed.kind == RequestScan::Kind::Line) {
    if (closed.line.size() > kMaxRequest || closed.line.find('\n') != std::string::npos) std::abort();
  }

  // 2. the JSON answers
  if (closed.kind == RequestScan::Kind::Line) {
    (void)isQuickDiagnosticsRequest(closed.line);
    parses(answer(closed.line));
    parses(dumpJson(json{{closed.line, json{{"detail", closed.line}}}}, 2));
  } else {
    parses(requestErrorJson(closed.kind));
  }

  // 3. the real server
  const std::string reply = exchange(bytes, chunk);
  if (reply.empty() || reply.back() != '\n' || reply.find('\n') != reply.size() - 1) std::abort();
  parses(reply.substr(0, reply.size() - 1));
  return 0;
}
