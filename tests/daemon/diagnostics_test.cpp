// The diagnostics socket on real AF_UNIX sockets: a request answered, an unknown request and a throwing handler
// answered with an error (the server lives on), an oversized request refused, a silent client dropped at its
// deadline without holding up the next, a stale socket replaced, a regular file in the way refused and kept, a live
// socket refused to a second server, only the server's own socket unlinked at its close, and stop() waking serve().
#include "facelight/daemon/diagnostics.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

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
