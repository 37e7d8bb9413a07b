// The diagnostics socket on real AF_UNIX sockets: a request answered, an unknown request and a throwing handler
// answered with an error (the server lives on), an oversized request refused, a silent client dropped at its
// deadline without holding up the next, a stale socket replaced, a regular file in the way refused and kept, a live
// socket refused to a second server, only the server's own socket unlinked at its close, and stop() waking serve().
// Issue 26, break 3 (a dozen silent connections denied every facelightctl): 50 silent clients held while a ping is
// answered at once, a half line dropped at its deadline while others are served, the oldest idle connection dropped
// over the cap, a slow request (snapshot) on a worker not delaying a ping, and the client's timeout honoured end to
// end (a server that never answers, one whose backlog is full, and facelightctl --timeout itself).
#include "facelight/daemon/diagnostics.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "unix_socket.hpp"

using namespace facelight;
using namespace facelight::daemon;
namespace fs = std::filesystem;

namespace {

std::string tempPath(const std::string& tag) {
  return (fs::temp_directory_path() / ("facelight-diag-" + tag + "-" + std::to_string(::getpid()))).string();
}

struct Served {
  std::unique_ptr<DiagnosticsServer> server;
  std::thread thread;
  std::uint64_t answered = 0;
  ~Served() {
    if (server) server->stop();
    if (thread.joinable()) thread.join();
  }
};

void serve(Served& s, const std::string& path, DiagnosticsServer::Handler h,
           Duration deadline = std::chrono::seconds(1)) {
  auto srv = DiagnosticsServer::open(path, std::move(h), deadline);
  ASSERT_TRUE(srv.ok()) << srv.error().message;
  s.server = std::move(*srv);
  s.thread = std::thread([&s] { s.answered = s.server->serve(); });
}

void serveWith(Served& s, const std::string& path, DiagnosticsServer::Handler h, DiagnosticsOptions o) {
  auto srv = DiagnosticsServer::open(path, std::move(h), std::move(o));
  ASSERT_TRUE(srv.ok()) << srv.error().message;
  s.server = std::move(*srv);
  s.thread = std::thread([&s] { s.answered = s.server->serve(); });
}

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

sockaddr_un unixAddress(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
  return a;
}

// A client that connects (non-blocking: a full backlog is a failure here, not a hang) and then says what it is told.
struct RawClient {
  int fd = -1;
  bool connected = false;
  explicit RawClient(const std::string& path) {
    fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    const sockaddr_un a = unixAddress(path);
    connected = fd >= 0 && ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawClient() {
    if (fd >= 0) ::close(fd);
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  bool send(std::string_view text) const {
    return ::send(fd, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size());
  }
  /// Still open on the server's side: nothing to read and no end of file.
  [[nodiscard]] bool held() const {
    char c;
    return ::recv(fd, &c, 1, MSG_DONTWAIT) < 0 && errno == EAGAIN;
  }
  /// Waits up to `ms` for the server to close it without an answer: true on end of file with nothing read.
  [[nodiscard]] bool closedWithin(int ms) const {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, ms) != 1) return false;
    char c;
    return ::recv(fd, &c, 1, MSG_DONTWAIT) == 0;
  }
};

std::string echo(std::string_view r) {
  if (r == "boom") throw std::runtime_error("handler bug");
  return "{\"echo\":\"" + std::string(r) + "\"}";
}

}  // namespace

TEST(Diagnostics, AnswersRequestsOneLineEach) {
  const std::string path = tempPath("answer");
  Served s;
  serve(s, path, echo);
  auto r = diagnosticsRequest(path, "status");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"echo\":\"status\"}");
  r = diagnosticsRequest(path, "boom");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, "{\"error\":\"internal error: handler bug\"}");
  r = diagnosticsRequest(path, "ping");  // the server survived the throwing handler
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, "{\"echo\":\"ping\"}");
  EXPECT_FALSE(diagnosticsRequest(path, "two\nlines").ok());
  EXPECT_EQ((fs::status(path).permissions() & fs::perms::all),
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::group_write);
  s.server->stop();
  s.thread.join();
  EXPECT_EQ(s.answered, 3u);
}

TEST(Diagnostics, AnOversizedRequestIsRefused) {
  const std::string path = tempPath("big");
  Served s;
  serve(s, path, echo);
  auto r = diagnosticsRequest(path, std::string(kMaxRequest + 100, 'x'));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NE(r->find("request longer than 1024 bytes"), std::string::npos) << *r;
}

TEST(Diagnostics, ASilentClientIsDroppedAtItsDeadline) {
  const std::string path = tempPath("silent");
  Served s;
  serve(s, path, echo, std::chrono::milliseconds(200));
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);  // connects, says nothing
  auto r = diagnosticsRequest(path, "after", std::chrono::seconds(3));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"echo\":\"after\"}");
  char c;
  EXPECT_EQ(::recv(fd, &c, 1, 0), 0);  // the silent one was closed without an answer
  ::close(fd);
}

TEST(Diagnostics, AStaleSocketIsReplacedAndAFileIsNot) {
  const std::string path = tempPath("stale");
  {
    // A killed daemon leaves its socket file behind: bind one and close it without unlinking.
    const int fd = hil::bindUnixSocket(path, SOCK_STREAM);
    ASSERT_GE(fd, 0);
    ::close(fd);
  }
  ASSERT_TRUE(fs::is_socket(path));
  auto second = DiagnosticsServer::open(path, echo);
  EXPECT_TRUE(second.ok()) << second.error().message;
  second = makeError("closed");
  EXPECT_FALSE(fs::exists(path));

  const std::string file = tempPath("file");
  std::ofstream(file) << "not a socket";
  auto refused = DiagnosticsServer::open(file, echo);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("not a socket is in the way"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(file));
  fs::remove(file);
}

TEST(Diagnostics, ASecondServerOnALiveSocketIsRefusedAndTakesNothing) {
  // Issue 26, break 4: a second daemon on the same path took the live one's socket and deleted it on exit.
  const std::string path = tempPath("two");
  Served first;
  serve(first, path, echo);
  {
    auto second = DiagnosticsServer::open(path, [](std::string_view) { return std::string("{\"second\":true}"); });
    ASSERT_FALSE(second.ok());
    EXPECT_NE(second.error().message.find("another facelightd is listening on " + path), std::string::npos)
        << second.error().message;
  }
  ASSERT_TRUE(fs::is_socket(path)) << "the refused server left the live socket where it was";
  auto r = diagnosticsRequest(path, "still");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"echo\":\"still\"}");
}

TEST(Diagnostics, AServerUnlinksOnlyTheSocketItMade) {
  // The first server's socket file is removed and a second server binds the path anew: the first, closing, must
  // leave the second's socket alone (it compares st_dev/st_ino with what its bind made).
  const std::string path = tempPath("mine");
  auto first = DiagnosticsServer::open(path, echo);
  ASSERT_TRUE(first.ok()) << first.error().message;
  ASSERT_EQ(::unlink(path.c_str()), 0);
  Served second;
  serve(second, path, [](std::string_view) { return std::string("{\"second\":true}"); });
  first = makeError("closed");  // the first server's destructor
  ASSERT_TRUE(fs::is_socket(path)) << "the first server deleted the second's socket";
  auto r = diagnosticsRequest(path, "who");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"second\":true}");
  second.server->stop();
  second.thread.join();
  second.server.reset();
  EXPECT_FALSE(fs::exists(path)) << "its own socket it removes";
}

TEST(Diagnostics, ClearErrors) {
  EXPECT_FALSE(DiagnosticsServer::open(std::string(200, 'a'), echo).ok());
  EXPECT_FALSE(DiagnosticsServer::open(tempPath("nohandler"), nullptr).ok());
  EXPECT_FALSE(DiagnosticsServer::open("/nonexistent-dir/x.sock", echo).ok());
  auto r = diagnosticsRequest(tempPath("nobody"), "status");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("is it running?"), std::string::npos);
}

TEST(Diagnostics, FiftySilentClientsHoldingConnectionsDoNotDelayAPing) {
  // Issue 26, break 3: requests were served one at a time, 1 s each, behind a backlog of 8.
  const std::string path = tempPath("fifty");
  Served s;
  serve(s, path, echo);
  std::vector<std::unique_ptr<RawClient>> silent;
  for (int i = 0; i < 50; ++i) {
    silent.push_back(std::make_unique<RawClient>(path));
    ASSERT_TRUE(silent.back()->connected) << "silent client " << i << " could not connect: " << std::strerror(errno);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // all accepted and waited on
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    auto r = diagnosticsRequest(path, "ping", std::chrono::milliseconds(900));
    const double ms = msSince(t0);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(*r, "{\"echo\":\"ping\"}");
    EXPECT_LT(ms, 200.0) << "ping " << i << " behind 50 silent clients";
  }
  int held = 0;
  for (const auto& c : silent) held += c->held() ? 1 : 0;
  EXPECT_EQ(held, 50) << "the silent clients are held until their own deadline, not dropped for the ping";
}

TEST(Diagnostics, AHalfLineIsDroppedAtItsDeadlineWhileOthersAreServed) {
  const std::string path = tempPath("half");
  Served s;
  serve(s, path, echo, std::chrono::milliseconds(300));
  const auto t0 = Clock::now();
  RawClient half(path);
  ASSERT_TRUE(half.connected);
  ASSERT_TRUE(half.send("sta"));  // and stalls
  int served = 0;
  while (msSince(t0) < 200) {
    const auto t1 = Clock::now();
    auto r = diagnosticsRequest(path, "light", std::chrono::seconds(1));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(*r, "{\"echo\":\"light\"}");
    EXPECT_LT(msSince(t1), 100.0);
    ++served;
  }
  EXPECT_GT(served, 10);
  EXPECT_TRUE(half.held()) << "before its deadline it is still waited on";
  ASSERT_TRUE(half.closedWithin(1000)) << "the half line was neither dropped nor answered";
  const double at = msSince(t0);
  EXPECT_GE(at, 280.0);
  EXPECT_LE(at, 600.0) << "dropped at its own deadline (300 ms)";
}

TEST(Diagnostics, OverTheCapTheOldestIdleConnectionIsDroppedAndLogged) {
  const std::string path = tempPath("cap");
  std::mutex m;
  std::vector<std::string> lines;
  DiagnosticsOptions o;
  o.maxConnections = 4;
  o.log = [&](const std::string& l) {
    std::lock_guard g(m);
    lines.push_back(l);
  };
  Served s;
  serveWith(s, path, echo, o);
  const auto settle = [] { std::this_thread::sleep_for(std::chrono::milliseconds(30)); };
  RawClient a(path);
  settle();
  RawClient b(path);
  ASSERT_TRUE(b.send("pi"));  // not idle: it has sent part of its line
  settle();
  RawClient c(path);
  settle();
  RawClient d(path);
  settle();
  ASSERT_TRUE(a.connected && b.connected && c.connected && d.connected);
  auto r = diagnosticsRequest(path, "ping", std::chrono::milliseconds(500));  // the fifth
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"echo\":\"ping\"}");
  EXPECT_TRUE(a.closedWithin(200)) << "the oldest idle one makes room";
  EXPECT_TRUE(b.held()) << "b is older than c but has sent something";
  EXPECT_TRUE(c.held());
  EXPECT_TRUE(d.held());
  // The ping answered, b, c and d are open: e fills the cap again, and the next ping drops c, now the oldest idle.
  RawClient e(path);
  settle();
  ASSERT_TRUE(e.connected);
  EXPECT_TRUE(e.held()) << "at the cap, not over it";
  r = diagnosticsRequest(path, "ping", std::chrono::milliseconds(500));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(c.closedWithin(200));
  EXPECT_TRUE(b.held());
  EXPECT_TRUE(d.held());
  EXPECT_TRUE(e.held());
  ASSERT_TRUE(b.send("ng\n"));  // b finishes its line and is answered
  pollfd p{b.fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 500), 1);
  char buf[64] = {};
  EXPECT_GT(::recv(b.fd, buf, sizeof buf - 1, 0), 0);
  EXPECT_STREQ(buf, "{\"echo\":\"ping\"}\n");
  std::lock_guard g(m);
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.front().find("over the cap of 4 connections, 1 dropped (the oldest idle first)"), std::string::npos)
      << lines.front();
}

TEST(Diagnostics, ASlowRequestDoesNotDelayAPingAndWorkersAreBounded) {
  const std::string path = tempPath("slow");
  std::atomic<int> running{0}, most{0};
  const auto handler = [&](std::string_view r) -> std::string {
    if (r != "snapshot") return echo(r);
    const int now = ++running;
    for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(600));  // as a snapshot waits for frames
    --running;
    return "{\"snapshot\":true}";
  };
  DiagnosticsOptions o;
  o.maxWorkers = 2;
  Served s;
  serveWith(s, path, handler, o);
  std::vector<std::future<Result<std::string>>> slow;
  for (int i = 0; i < 3; ++i)
    slow.push_back(std::async(std::launch::async, [&] { return diagnosticsRequest(path, "snapshot"); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // two in the handler, one queued
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    auto r = diagnosticsRequest(path, "ping", std::chrono::seconds(1));
    const double ms = msSince(t0);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(*r, "{\"echo\":\"ping\"}");
    EXPECT_LT(ms, 100.0) << "a ping waited for a snapshot";
  }
  for (auto& f : slow) {
    auto r = f.get();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(*r, "{\"snapshot\":true}");
  }
  EXPECT_EQ(most.load(), 2) << "at most maxWorkers slow requests at once";
  s.server->stop();
  s.thread.join();
  EXPECT_EQ(s.answered, 6u);
}

TEST(Diagnostics, AThrowingSlowHandlerIsAnsweredWithAnError) {
  const std::string path = tempPath("slowboom");
  Served s;
  serve(s, path, [](std::string_view r) -> std::string {
    if (r == "record stop") throw std::runtime_error("disk gone");
    return echo(r);
  });
  auto r = diagnosticsRequest(path, "record stop");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, "{\"error\":\"internal error: disk gone\"}");
}

namespace {

// A listener that accepts (when `accepting`) and never answers; the last connections it holds until destroyed.
struct MuteServer {
  int listenFd = -1;
  std::atomic<bool> done{false};
  std::thread thread;
  MuteServer(const std::string& path, int backlog, bool accepting) {
    listenFd = hil::bindUnixSocket(path, SOCK_STREAM);
    if (listenFd < 0 || ::listen(listenFd, backlog) != 0) return;
    if (accepting)
      thread = std::thread([this] {
        std::vector<int> held;
        while (!done) {
          pollfd p{listenFd, POLLIN, 0};
          if (::poll(&p, 1, 20) == 1) held.push_back(::accept4(listenFd, nullptr, nullptr, SOCK_CLOEXEC));
        }
        for (int fd : held) ::close(fd);
      });
  }
  ~MuteServer() {
    done = true;
    if (thread.joinable()) thread.join();
    if (listenFd >= 0) ::close(listenFd);
  }
};

// The request on a thread of its own, so that a client that ignores its timeout fails the test instead of hanging it.
Result<std::string> requestWithin(const std::string& path, Duration timeout, double& tookMs) {
  const auto t0 = Clock::now();
  auto f = std::async(std::launch::async, [&] { return diagnosticsRequest(path, "ping", timeout); });
  if (f.wait_for(std::chrono::seconds(3)) != std::future_status::ready) {
    ADD_FAILURE() << "the request is still waiting after 3 s";
    ::unlink(path.c_str());
    std::_Exit(1);  // its thread is stuck in a syscall: nothing to join
  }
  auto r = f.get();
  tookMs = msSince(t0);
  return r;
}

}  // namespace

TEST(Diagnostics, TheClientTimeoutBoundsAServerThatAcceptsAndNeverAnswers) {
  const std::string path = tempPath("mute");
  MuteServer mute(path, 8, true);
  ASSERT_GE(mute.listenFd, 0);
  double ms = 0;
  auto r = requestWithin(path, std::chrono::milliseconds(300), ms);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("did not answer within the timeout"), std::string::npos) << r.error().message;
  EXPECT_GE(ms, 290.0);
  EXPECT_LE(ms, 500.0);
  ::unlink(path.c_str());
}

TEST(Diagnostics, TheClientTimeoutBoundsTheConnectToAFullBacklog) {
  const std::string path = tempPath("full");
  MuteServer mute(path, 0, false);  // never accepts
  ASSERT_GE(mute.listenFd, 0);
  std::vector<std::unique_ptr<RawClient>> filling;
  for (int i = 0; i < 64; ++i) {
    filling.push_back(std::make_unique<RawClient>(path));
    if (!filling.back()->connected) break;
  }
  ASSERT_FALSE(filling.back()->connected) << "the backlog did not fill";
  double ms = 0;
  auto r = requestWithin(path, std::chrono::milliseconds(300), ms);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("did not take the connection within the timeout"), std::string::npos)
      << r.error().message;
  EXPECT_GE(ms, 290.0);
  EXPECT_LE(ms, 500.0);
  ::unlink(path.c_str());
}

TEST(Diagnostics, FacelightctlHonoursItsTimeoutEndToEnd) {
  // The program itself, beside this test's binary in the build tree (FACELIGHTCTL overrides); absent in the unit-only
  // (sanitizer) build, which makes no programs.
  const fs::path self = fs::read_symlink("/proc/self/exe");
  fs::path ctl = self.parent_path() / "../../firmware/daemon/facelightctl";
  if (const char* env = std::getenv("FACELIGHTCTL"); env && *env) ctl = env;
  if (!fs::exists(ctl)) GTEST_SKIP() << "no facelightctl at " << ctl;
  const std::string path = tempPath("ctl");
  MuteServer mute(path, 8, true);
  ASSERT_GE(mute.listenFd, 0);
  const auto t0 = Clock::now();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, 2);
    ::execl(ctl.c_str(), "facelightctl", "--socket", path.c_str(), "--timeout", "0.3", "ping", nullptr);
    std::_Exit(127);
  }
  int status = 0;
  for (;;) {  // waited for at most 3 s: a client that ignores --timeout fails here instead of hanging the test
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (msSince(t0) > 3000) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      FAIL() << "facelightctl --timeout 0.3 still running after 3 s";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double ms = msSince(t0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_LE(ms, 500.0);
  EXPECT_GE(ms, 290.0);
  ::unlink(path.c_str());
}

TEST(Diagnostics, WhoMayAskIsRootTheDaemonsUserOrTheGroup) {
  // Issue 26: access rested on the socket's file mode alone. SO_PEERCRED's uid and gid against the rule.
  EXPECT_FALSE(peerRefusal(0, 0, "facelight"));
  EXPECT_FALSE(peerRefusal(::geteuid(), 12345, "facelight"));
  EXPECT_FALSE(peerRefusal(65534, 65534, ""));  // no group configured: the file mode decides
  const auto noGroup = peerRefusal(65534, 65534, "no-such-group-facelight-test");
  ASSERT_TRUE(noGroup);
  EXPECT_NE(noGroup->find("uid 65534"), std::string::npos) << *noGroup;
  EXPECT_NE(noGroup->find("no group no-such-group-facelight-test"), std::string::npos) << *noGroup;
  if (::geteuid() == 0) {  // "root" is a group on every Debian system; nobody (65534) is not in it
    EXPECT_FALSE(peerRefusal(65534, 0, "root"));  // its primary group is the group
    const auto notMember = peerRefusal(65534, 65534, "root");
    ASSERT_TRUE(notMember);
    EXPECT_NE(notMember->find("not root, the daemon's user or a member of group root"), std::string::npos);
  }
}

TEST(Diagnostics, APeerOutsideTheRuleIsRefusedAndNamedInTheLog) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to ask as another user (setuid in a child)";
  const std::string path = tempPath("peer");
  std::vector<std::string> logged;
  std::mutex m;
  DiagnosticsOptions o;
  o.group = "no-such-group-facelight-test";
  o.log = [&](const std::string& line) {
    std::lock_guard<std::mutex> l(m);
    logged.push_back(line);
  };
  auto server = DiagnosticsServer::open(path, echo, o);
  ASSERT_TRUE(server.ok()) << server.error().message;
  ASSERT_EQ(::chmod(path.c_str(), 0666), 0);  // past the file mode: the credentials decide
  std::thread t([&] { (*server)->serve(); });
  auto mine = diagnosticsRequest(path, "root asks");
  ASSERT_TRUE(mine.ok()) << mine.error().message;
  EXPECT_EQ(*mine, "{\"echo\":\"root asks\"}");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  if (child == 0) {  // nobody asks: only async-signal-safe calls until _exit
    ::close(fds[0]);
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
    const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.c_str(), std::min(path.size(), sizeof a.sun_path - 1));
    if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) ::_exit(4);
    // MSG_NOSIGNAL: the server may refuse and close before the request is written; a plain write() would then
    // kill the child with SIGPIPE (status 13) instead of letting it read the refusal already sent.
    (void)::send(s, "ping\n", 5, MSG_NOSIGNAL);
    char buf[512];
    ssize_t n, total = 0;
    while ((n = ::read(s, buf, sizeof buf)) > 0) (void)::write(fds[1], buf, static_cast<std::size_t>(n)), total += n;
    ::_exit(total > 0 ? 0 : 5);
  }
  ::close(fds[1]);
  std::string answer;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) answer.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_NE(answer.find("permission denied: uid 65534"), std::string::npos) << answer;
  EXPECT_EQ(answer.find("echo"), std::string::npos) << "the handler ran for a refused peer";
  (*server)->stop();
  t.join();
  std::lock_guard<std::mutex> l(m);
  bool named = false;
  for (const auto& line : logged)
    named |= line.find("refused pid") != std::string::npos && line.find("uid 65534") != std::string::npos;
  EXPECT_TRUE(named);
}
