// The daemon's heartbeat verdict and its systemd notifications: fresh, stale, never started and finished workers;
// the STATUS line; sd_notify(3) datagrams received on a real notify socket.
#include "facelight/daemon/health.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "facelight/daemon/notify.hpp"
#include "unix_socket.hpp"

using namespace facelight;
using namespace facelight::daemon;

namespace {
Timestamp at(int ms) { return Timestamp{std::chrono::milliseconds(ms)}; }
}  // namespace

TEST(Health, EveryWorkerFreshIsHealthy) {
  Heartbeats h;
  const auto a = h.add("capture"), b = h.add("imu");
  h.beat(a, at(1000), 1);
  h.beat(b, at(1900), 5);
  h.setState(a, "streaming");
  const HealthVerdict v = judge(h.snapshot(), at(2000), std::chrono::seconds(1));
  EXPECT_TRUE(v.healthy);
  EXPECT_TRUE(v.stale.empty());
  EXPECT_EQ(v.status, "capture 1 streaming, imu 5 starting");
}

TEST(Health, AStaleOrSilentWorkerIsNamed) {
  Heartbeats h;
  const auto a = h.add("capture");
  h.add("estimate");  // never beats
  h.beat(a, at(0));
  HealthVerdict v = judge(h.snapshot(), at(1000), std::chrono::milliseconds(1000));
  EXPECT_FALSE(v.healthy);  // estimate never started
  ASSERT_EQ(v.stale.size(), 1u);
  EXPECT_EQ(v.stale[0], "estimate");
  v = judge(h.snapshot(), at(1001), std::chrono::milliseconds(1000));  // capture 1 ms past its age
  EXPECT_EQ(v.stale.size(), 2u);
  EXPECT_NE(v.status.find("stale: capture estimate"), std::string::npos) << v.status;
}

TEST(Health, AFinishedWorkerIsNeverStale) {
  Heartbeats h;
  const auto a = h.add("capture");
  h.finish(a, at(0));
  const HealthVerdict v = judge(h.snapshot(), at(1'000'000), std::chrono::seconds(1));
  EXPECT_TRUE(v.healthy);
  EXPECT_EQ(h.snapshot()[0].state, "finished");
}

TEST(Health, AFailedWorkerIsUnhealthyAtOnce) {
  Heartbeats h;
  const auto a = h.add("capture");
  h.beat(a, at(1000));
  h.fail(a, "failed");
  const HealthVerdict v = judge(h.snapshot(), at(1000), std::chrono::seconds(3));
  EXPECT_FALSE(v.healthy);
  ASSERT_EQ(v.stale.size(), 1u);
  EXPECT_EQ(v.status, "capture 0 failed; stale: capture");
}

TEST(Health, ANonPositiveAgeIsNeverHealthy) {
  Heartbeats h;
  h.beat(h.add("x"), at(5));
  const HealthVerdict v = judge(h.snapshot(), at(5), Duration::zero());
  EXPECT_FALSE(v.healthy);
  EXPECT_NE(v.status.find("invalid heartbeat age"), std::string::npos);
  EXPECT_TRUE(judge({}, at(0), std::chrono::seconds(1)).healthy);  // nothing to wait for
}

TEST(Notify, StatusIsOneShortLine) {
  EXPECT_EQ(statusLine("a\nb\rc"), "a b c");
  EXPECT_EQ(statusLine(std::string(500, 'x')).size(), 240u);
}

TEST(Notify, WithoutANotifySocketEveryCallIsANoOp) {
  ::unsetenv("NOTIFY_SOCKET");
  SystemdNotifier n;
  EXPECT_FALSE(n.active());
  EXPECT_FALSE(n.watchdogPeriod().has_value());
  EXPECT_TRUE(n.ready("x").ok());
  EXPECT_TRUE(n.watchdog().ok());
}

TEST(Notify, DatagramsReachTheNotifySocket) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("facelight-notify-" + std::to_string(::getpid()))).string();
  const int fd = hil::bindUnixSocket(path, SOCK_DGRAM);
  ASSERT_GE(fd, 0);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "4000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  SystemdNotifier n;
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  EXPECT_TRUE(n.active());
  ASSERT_TRUE(n.watchdogPeriod().has_value());
  EXPECT_EQ(*n.watchdogPeriod(), std::chrono::seconds(4));
  auto receive = [&] {
    char buf[512];
    const ssize_t k = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return k > 0 ? std::string(buf, static_cast<std::size_t>(k)) : std::string("(nothing)");
  };
  // sd_notify reads $NOTIFY_SOCKET at each call: the notifier remembers only that it is active.
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ASSERT_TRUE(n.ready("front 1 streaming\nsecond line").ok());
  EXPECT_EQ(receive(), "READY=1\nSTATUS=front 1 streaming second line");
  ASSERT_TRUE(n.watchdog().ok());
  EXPECT_EQ(receive(), "WATCHDOG=1");
  ASSERT_TRUE(n.trigger("camera failed").ok());
  EXPECT_EQ(receive(), "WATCHDOG=trigger\nSTATUS=camera failed");
  ASSERT_TRUE(n.stopping().ok());
  EXPECT_EQ(receive(), "STOPPING=1");
  ::unsetenv("NOTIFY_SOCKET");
  ::close(fd);
  ::unlink(path.c_str());
}
