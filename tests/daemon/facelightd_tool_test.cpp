// facelightd and facelightctl as programs, on recordings: a fast replay logging every estimate and exiting 0; a
// paced replay asked over the diagnostics socket by facelightctl while it runs, then stopped by SIGTERM; the
// systemd protocol seen on a real notify socket (READY after the first estimate, WATCHDOG while healthy, STOPPING);
// clear errors for bad command lines and absent hardware; SIGUSR1/2 ignored, a second daemon on the live socket
// refused, facelightctl's exit status on every error answer; and the shipped unit, sysusers and tmpfiles files checked
// by systemd's own tools where they are installed.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include "facelight/tracking/synthetic.hpp"
#include "replay_fixture.hpp"
#include "unix_socket.hpp"

using namespace facelight;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = FACELIGHT_SOURCE_DIR;

fs::path temp(const std::string& tag) {
  return fs::temp_directory_path() / ("facelightd-tool-" + tag + "-" + std::to_string(::getpid()));
}

struct Output {
  int rc = -1;
  std::string text;  // stdout + stderr
};

Output runCommand(const std::string& cmd) {
  Output o;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return o;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) o.text += buf.data();
  const int st = ::pclose(p);
  o.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

fs::path noFaceReplay(const std::string& tag, int frames, const cv::Mat& back = {}) {
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(240, 320, CV_8UC1, cv::Scalar(100));
  spec.frames = frames;
  spec.back = back;
  const fs::path file = temp(tag).string() + ".flrec";
  EXPECT_TRUE(hil::writeReplay(file, spec).ok());
  return file;
}

bool landmarkModelPresent() { return fs::exists("/usr/share/dlib/shape_predictor_68_face_landmarks.dat"); }

// A child process with its stderr in a file; killed on destruction if still running.
struct Child {
  pid_t pid = -1;
  fs::path log;
  ~Child() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
  int wait() {
    int st = 0;
    ::waitpid(pid, &st, 0);
    pid = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  /// The exit status within `limit`; nullopt if still running then (it is killed on destruction), -1 for a signal.
  std::optional<int> waitFor(std::chrono::milliseconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    for (;;) {
      int st = 0;
      if (::waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      if (std::chrono::steady_clock::now() > end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::string text() const {
    std::ifstream in(log);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
};

void spawn(Child& c, const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
  c.log = temp("child-log");
  c.pid = ::fork();
  if (c.pid == 0) {
    for (const std::string& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::FILE* f = std::fopen(c.log.c_str(), "w");
    if (f) {
      ::dup2(::fileno(f), 2);
      ::dup2(::fileno(f), 1);
    }
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
}

}  // namespace

TEST(FacelightdTool, AFastReplayLogsEveryEstimateAndExitsCleanly) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("fast", 20), log = temp("fast.jsonl"), sock = temp("fast.sock");
  const Output o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --replay-pace fast --socket " +
                              sock.string() + " --log-json " + log.string());
  EXPECT_EQ(o.rc, 0) << o.text;
  EXPECT_NE(o.text.find("stopping (finished) after 20 estimates"), std::string::npos) << o.text;
  std::ifstream in(log);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["sequence"], n);
    EXPECT_EQ(j["failure"], "no face in the frame");
    ++n;
  }
  EXPECT_EQ(n, 20);
  EXPECT_FALSE(fs::exists(sock)) << "the socket is removed on the way out";
  fs::remove(rec);
  fs::remove(log);
}

// The back path through the program: a recording with a back stream showing a tag on the ground, drawn headless.
TEST(FacelightdTool, AReplayWithABackStreamShowsTheFindOnTheMarker) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const tracking::CameraIntrinsics cam = tracking::pinholeFromFov(320, 240, degToRad(60));
  auto family = tracking::tagFamilyInfo("tag36h11");
  ASSERT_TRUE(family.ok());
  auto tag = tracking::tagTarget(*family, 3, 0.3, tracking::lookAtTarget(2.5, degToRad(-50)));
  ASSERT_TRUE(tag.ok());
  const cv::Mat back = tracking::renderScene(cam, {*tag});
  const fs::path rec = noFaceReplay("back", 6, back), dir = temp("frames"), sock = temp("back.sock");
  Output o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --replay-pace fast --socket " +
                        sock.string() + " --output surfaceless:" + dir.string() + " --marker 3,0.3 --find arch");
  if (o.text.find("EGL") != std::string::npos && o.rc != 0) GTEST_SKIP() << "no EGL here: " << o.text;
  EXPECT_EQ(o.rc, 0) << o.text;
  int shown = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const cv::Mat f = cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(f.size(), back.size()) << e.path();
    cv::Mat diff;
    cv::absdiff(f, back, diff);
    EXPECT_GT(cv::countNonZero(diff > 8), 200) << e.path() << ": the find is not drawn";
    ++shown;
  }
  EXPECT_EQ(shown, 6);
  // The wrong marker: every frame shown as the camera saw it.
  fs::remove_all(dir);
  o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --replay-pace fast --socket " +
                 sock.string() + " --output surfaceless:" + dir.string() + " --marker 4,0.3");
  EXPECT_EQ(o.rc, 0) << o.text;
  for (const auto& e : fs::directory_iterator(dir)) {
    cv::Mat diff;
    cv::absdiff(cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE), back, diff);
    EXPECT_EQ(cv::countNonZero(diff > 2), 0) << e.path();
  }
  // Bad back-path arguments are named before anything starts.
  o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --output surfaceless --marker 3");
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("--marker wants ID,SIZE_M"), std::string::npos) << o.text;
  o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --output surfaceless --find /no/such.flprt");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("--find '/no/such.flprt': neither a site model"), std::string::npos) << o.text;
  o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " --output hologram");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("--output: kms, surfaceless[:DIR] or none"), std::string::npos) << o.text;
  const fs::path frontOnly = noFaceReplay("front-only", 2);
  o = runCommand(std::string(FACELIGHTD) + " --replay " + frontOnly.string() + " --output surfaceless");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("back stream"), std::string::npos) << o.text;
  fs::remove_all(dir);
  fs::remove(rec);
  fs::remove(frontOnly);
}

TEST(FacelightdTool, FacelightctlAsksARunningDaemonAndSigtermStopsIt) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("paced", 600);                   // 20 s at 30 fps, paced
  const fs::path run = temp("paced-run"), sock = run / "diag.sock";  // a folder of its own, as /run/facelight
  fs::create_directories(run);
  Child d;
  spawn(d, {FACELIGHTD, "--replay", rec.string(), "--replay-pace", "recorded", "--socket", sock.string()});
  Output status;
  for (int i = 0; i < 300; ++i) {  // the landmark model takes a second or two to load
    status = runCommand(std::string(FACELIGHTCTL) + " status --socket " + sock.string());
    if (status.rc == 0 && status.text.find("\"estimates\":0") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(status.rc, 0) << status.text << d.text();
  const auto j = nlohmann::json::parse(status.text);
  EXPECT_TRUE(j["healthy"]) << status.text;
  EXPECT_GT(j["estimates"].get<int>(), 0);
  EXPECT_EQ(j["workers"].size(), 3u);
  // Paced, the frames and the IMU keep their recorded offset (one replay epoch): every frame finds its orientation.
  EXPECT_EQ(j["frames_without_orientation"], 0) << status.text;
  EXPECT_TRUE(j["imu"]["aligned"]);
  const Output light = runCommand(std::string(FACELIGHTCTL) + " light --socket " + sock.string());
  EXPECT_EQ(light.rc, 0) << light.text;
  EXPECT_NE(light.text.find("no face in the frame"), std::string::npos);
  const Output bad = runCommand(std::string(FACELIGHTCTL) + " reboot --socket " + sock.string());
  EXPECT_EQ(bad.rc, 1);
  EXPECT_NE(bad.text.find("unknown request"), std::string::npos);
  // SIGUSR1 and SIGUSR2 are ignored (their default action ended the daemon).
  ASSERT_EQ(::kill(d.pid, SIGUSR1), 0);
  ASSERT_EQ(::kill(d.pid, SIGUSR2), 0);
  // A second daemon on the same socket is refused and leaves the live one's socket alone (issue 26, break 4).
  const Output second = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() +
                                   " --replay-pace fast --socket " + sock.string());
  EXPECT_NE(second.rc, 0) << second.text;
  EXPECT_NE(second.text.find("another facelightd is listening on " + sock.string()), std::string::npos) << second.text;
  EXPECT_EQ(runCommand(std::string(FACELIGHTCTL) + " ping --socket " + sock.string()).rc, 0) << d.text();
  // The snapshot lands beside the socket (the default --snapshot-dir), over the same protocol.
  const Output shot = runCommand(std::string(FACELIGHTCTL) + " snapshot --socket " + sock.string());
  ASSERT_EQ(shot.rc, 0) << shot.text;
  const fs::path png = sock.parent_path() / "front.png";
  EXPECT_EQ(nlohmann::json::parse(shot.text)["front"]["file"], png.string()) << shot.text;
  EXPECT_EQ(cv::imread(png.string()).size(), cv::Size(320, 240)) << shot.text;
  ASSERT_EQ(::kill(d.pid, SIGTERM), 0);
  EXPECT_EQ(d.wait(), 0);
  EXPECT_NE(d.text().find("stopping (SIGTERM)"), std::string::npos) << d.text();
  fs::remove(rec);
  fs::remove_all(run);
}

TEST(FacelightdTool, FacelightctlExitsNonZeroOnEveryErrorAnswer) {
  // snapshot's refusal is {"cameras": {...}, "error": ...}: its first key is not "error", and facelightctl exited 0.
  // A socket that answers like the daemon, one connection per answer.
  const fs::path sock = temp("ctl-answers") / "diag.sock";
  fs::create_directories(sock.parent_path());
  const int fd = hil::bindUnixSocket(sock.string(), SOCK_STREAM);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  const std::vector<std::pair<std::string, int>> answers = {
      {R"({"cameras":{"front":{"error":"no front frame within 2000 ms"}},"error":"no snapshot written"})", 1},
      {R"({"error":"snapshots are off"})", 1},
      {R"({"front":{"file":"/run/facelight/front.png"}})", 0},
      {R"(not json)", 1}};
  std::thread server([&] {
    for (const auto& [text, rc] : answers) {
      const int c = ::accept(fd, nullptr, nullptr);
      if (c < 0) return;
      char buf[256];
      for (ssize_t n; (n = ::recv(c, buf, sizeof buf, 0)) > 0;)  // the request, to its '\n'
        if (std::memchr(buf, '\n', static_cast<std::size_t>(n))) break;
      const std::string line = text + "\n";
      (void)::send(c, line.data(), line.size(), MSG_NOSIGNAL);
      ::close(c);
    }
  });
  for (const auto& [text, rc] : answers) {
    const Output o = runCommand(std::string(FACELIGHTCTL) + " snapshot --socket " + sock.string());
    EXPECT_EQ(o.rc, rc) << text << "\n" << o.text;
  }
  server.join();
  ::close(fd);
  fs::remove_all(sock.parent_path());
}

TEST(FacelightdTool, FacelightctlRecordsTheSessionAndTheRecordingReplays) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("record-src", 600);  // 20 s at 30 fps, paced: the daemon as it runs live
  const fs::path run = temp("record-run"), sock = run / "diag.sock", dir = run / "recordings";
  fs::create_directories(run);
  Child d;
  spawn(d, {FACELIGHTD, "--replay", rec.string(), "--replay-pace", "recorded", "--socket", sock.string(),
            "--record-dir", dir.string(), "--record-keep-free-mib", "1"});
  const std::string ctl = std::string(FACELIGHTCTL) + " --socket " + sock.string() + " ";
  Output status;
  for (int i = 0; i < 300; ++i) {
    status = runCommand(ctl + "status");
    if (status.rc == 0 && status.text.find("\"estimates\":0") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(status.rc, 0) << status.text << d.text();
  Output o = runCommand(ctl + "record");
  EXPECT_EQ(o.rc, 0) << o.text;
  EXPECT_EQ(nlohmann::json::parse(o.text)["recording"], false) << o.text;
  o = runCommand(ctl + "record start field.flrec");
  ASSERT_EQ(o.rc, 0) << o.text;
  EXPECT_EQ(nlohmann::json::parse(o.text)["file"], (dir / "field.flrec").string()) << o.text;
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  o = runCommand(ctl + "record");
  EXPECT_EQ(nlohmann::json::parse(o.text)["recording"], true) << o.text;
  o = runCommand(ctl + "record start other.flrec");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("already recording to"), std::string::npos) << o.text;
  o = runCommand(ctl + "record stop");
  ASSERT_EQ(o.rc, 0) << o.text;
  const auto stopped = nlohmann::json::parse(o.text);
  EXPECT_EQ(stopped["state"], "stopped") << o.text;
  const int frames = stopped["frames"].value("front", 0);
  EXPECT_GE(frames, 5) << o.text;
  EXPECT_GT(stopped["imu_samples"].get<int>(), frames) << o.text;
  o = runCommand(ctl + "record start field.flrec");  // the name is taken: never overwritten
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("refusing to overwrite"), std::string::npos) << o.text;
  ASSERT_EQ(::kill(d.pid, SIGTERM), 0);
  EXPECT_EQ(d.wait(), 0) << d.text();
  // The session replays as hardware: every recorded frame read once.
  const fs::path log = run / "replay.jsonl";
  o = runCommand(std::string(FACELIGHTD) + " --replay " + (dir / "field.flrec").string() +
                 " --replay-pace fast --socket " + (run / "replay.sock").string() + " --log-json " + log.string());
  EXPECT_EQ(o.rc, 0) << o.text;
  std::ifstream in(log);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, frames) << o.text;
  fs::remove(rec);
  fs::remove_all(run);
}

TEST(FacelightdTool, TellsSystemdReadyWatchdogAndStopping) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("notify", 60), sock = temp("notify.sock"), ns = temp("notify-dgram");
  const int fd = hil::bindUnixSocket(ns.string(), SOCK_DGRAM);
  ASSERT_GE(fd, 0);
  // Read as systemd does, while the daemon runs: an unread datagram queue (10 deep) would block its sender.
  std::vector<std::string> messages;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    char buf[1024];
    while (!done) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 50) > 0)
        if (const ssize_t k = ::recv(fd, buf, sizeof buf, 0); k > 0)
          messages.emplace_back(buf, static_cast<std::size_t>(k));
    }
    for (ssize_t k; (k = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT)) > 0;)
      messages.emplace_back(buf, static_cast<std::size_t>(k));
  });
  Child d;
  spawn(d, {FACELIGHTD, "--replay", rec.string(), "--replay-pace", "recorded", "--socket", sock.string()},
        {"NOTIFY_SOCKET=" + ns.string(), "WATCHDOG_USEC=400000"});
  EXPECT_EQ(d.wait(), 0) << d.text();
  done = true;
  reader.join();
  ::close(fd);
  ::unlink(ns.c_str());
  fs::remove(rec);
  ASSERT_FALSE(messages.empty());
  std::size_t ready = messages.size(), firstWatchdog = messages.size();
  for (std::size_t i = 0; i < messages.size(); ++i) {
    if (messages[i].rfind("READY=1\nSTATUS=", 0) == 0 && ready == messages.size()) ready = i;
    if (messages[i] == "WATCHDOG=1" && firstWatchdog == messages.size()) firstWatchdog = i;
  }
  ASSERT_LT(ready, messages.size()) << "no READY=1";
  ASSERT_LT(firstWatchdog, messages.size()) << "no WATCHDOG=1";
  EXPECT_EQ(messages.back(), "STOPPING=1");
  EXPECT_NE(messages[ready].find("estimate"), std::string::npos) << messages[ready];
}

TEST(FacelightdTool, BadCommandLinesAndAbsentHardwareGetClearErrors) {
  Output o = runCommand(std::string(FACELIGHTD));
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("exactly one of --board (live) or --replay"), std::string::npos) << o.text;
  o = runCommand(std::string(FACELIGHTD) + " --replay /nonexistent/run.flrec");
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("/nonexistent/run.flrec"), std::string::npos) << o.text;
  o = runCommand(std::string(FACELIGHTD) + " --replay x --replay-pace sometimes");
  EXPECT_EQ(o.rc, 1);
  o = runCommand(std::string(FACELIGHTD) + " --replay x --light-hold -1");
  EXPECT_EQ(o.rc, 2);
  EXPECT_NE(o.text.find("--light-hold"), std::string::npos) << o.text;
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  if (fs::exists("/dev/i2c-1") || fs::exists("/dev/video0")) GTEST_SKIP() << "this machine has camera/IMU devices";
  // The devkit's board file on a machine without its camera: the IMU is reported missing and left out; the camera
  // it cannot run without is named in the error.
  o = runCommand(std::string(FACELIGHTD) + " --board " + (kSource / "board/devkit.toml").string() + " --socket " +
                 temp("board.sock").string());
  EXPECT_EQ(o.rc, 1);
  EXPECT_NE(o.text.find("running without the IMU"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("libcamera i2c0mux/i2c@1/imx219"), std::string::npos)
      << o.text;  // the CSI camera, by libcamera
}

// Every number of the command line is finite and in its range, or facelightd exits 2 naming the option and the range
// before anything starts (issue 26: NaN and 1e300 elevations, --light-hold nan and --replay-speed 1e-300 were taken,
// a huge --record-keep-free-mib wrapped to 0 in bytes and turned the free-space guard off, "-1" read as 2^64 - 1).
TEST(FacelightdTool, EveryNumberOfTheCommandLineIsFiniteAndInItsRange) {
  const fs::path rec = noFaceReplay("numbers", 2);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--site 37.97,23.72,nan", "--site 37.97,23.72,nan: latitude must be in [-90, 90]"},
      {"--site 37.97,23.72,1e300", "elevation in (-9000, 9000) m"},
      {"--site=37.97,23.72,-9000", "elevation in (-9000, 9000) m"},
      {"--site nan,23.72", "latitude must be in [-90, 90]"},
      {"--site 37.97,inf", "longitude in [-180, 180]"},
      {"--light-hold nan", "--light-hold nan: wants a finite number in [0, 60] s"},
      {"--light-hold inf", "--light-hold inf: wants a finite number in [0, 60] s"},
      {"--replay-speed 1e-300", "--replay-speed 1e-300: wants a finite number in [0.001, 1000]"},
      {"--replay-speed 1e300", "--replay-speed 1e+300: wants a finite number in [0.001, 1000]"},
      {"--replay-speed nan", "--replay-speed nan: wants a finite number in [0.001, 1000]"},
      {"--record-max-seconds nan", "--record-max-seconds nan: wants a finite number in [1, 86400] s"},
      {"--record-max-mib 0", "--record-max-mib '0': wants a whole number in [1, 1048576] MiB"},
      {"--record-max-mib=-1", "--record-max-mib '-1': wants a whole number in [1, 1048576] MiB"},
      {"--record-keep-free-mib 17592186044416",
       "--record-keep-free-mib '17592186044416': wants a whole number in [0, 17592186044415] MiB"},
      {"--record-keep-free-mib 18446744073709551615", "--record-keep-free-mib '18446744073709551615'"},
      {"--record-keep-free-mib 99999999999999999999999", "--record-keep-free-mib '99999999999999999999999'"},
      {"--record-keep-free-mib=-1", "--record-keep-free-mib '-1'"},
      {"--detect-every 0", "--detect-every '0': wants a whole number in [1, 2147483647] frames"},
      {"--detect-every 1e3", "--detect-every '1e3'"},
      {"--estimates=-1", "--estimates '-1': wants a whole number in [0, 18446744073709551615]"},
      {"--user-face-frames 2", "--user-face-frames '2': wants a whole number in [3, 2147483647] frames"},
      {"--user-shape-frames=-1", "--user-shape-frames '-1'"},
      {"--input-gamma nan", "--input-gamma nan: wants a finite number in [0.5, 4]"},
      {"--marker 1e300,0.16", "--marker wants ID,SIZE_M"},
      {"--marker 0,inf", "--marker wants ID,SIZE_M"},
      {"--light-hold abc", "--light-hold"},  // CLI11's own refusal: the usage status too
  };
  for (const auto& [args, message] : bad) {
    const Output o = runCommand(std::string(FACELIGHTD) + " --replay " + rec.string() + " " + args);
    EXPECT_EQ(o.rc, 2) << args << "\n" << o.text;
    EXPECT_NE(o.text.find(message), std::string::npos) << args << "\n" << o.text;
  }
  // The bounds themselves are taken (the replay is not found: exit 1, past the numbers).
  const Output o = runCommand(std::string(FACELIGHTD) +
                              " --replay /nonexistent.flrec --site=-90,180,8999 --light-hold 60 --replay-speed 0.001 "
                              "--record-keep-free-mib 17592186044415 --record-max-mib 1048576 --detect-every 1 "
                              "--estimates 18446744073709551615 --marker 586,0.16");
  EXPECT_EQ(o.rc, 1) << o.text;
  EXPECT_NE(o.text.find("/nonexistent.flrec"), std::string::npos) << o.text;
  fs::remove(rec);
}

// --log-json appends, as its help says (it truncated), and every line the disk refuses is counted: said once on
// stderr, and the exit status is 3 (a full disk cut the log silently with rc 0). /dev/full refuses every write.
TEST(FacelightdTool, TheJsonLogIsAppendedToAndALostLineIsAFailure) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("append", 5), log = temp("append.jsonl"), sock = temp("append.sock");
  std::ofstream(log) << "{\"kept\":true}\n";
  const std::string run = std::string(FACELIGHTD) + " --replay " + rec.string() + " --replay-pace fast --socket " +
                          sock.string() + " --log-json ";
  Output o = runCommand(run + log.string());
  EXPECT_EQ(o.rc, 0) << o.text;
  o = runCommand(run + log.string());
  EXPECT_EQ(o.rc, 0) << o.text;
  std::ifstream in(log);
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(lines.size(), 11u) << "the line before and two runs of 5";
  EXPECT_EQ(lines[0], nlohmann::json::parse("{\"kept\":true}"));
  EXPECT_EQ(lines[1]["sequence"], 0);
  EXPECT_EQ(lines[5]["sequence"], 4);
  EXPECT_EQ(lines[6]["sequence"], 0);
  EXPECT_EQ(lines[10]["sequence"], 4);
  fs::remove(log);
  if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "/dev/full not writable here";
  o = runCommand(run + "/dev/full");
  EXPECT_EQ(o.rc, 3) << o.text;
  const std::string refused = "--log-json '/dev/full': No space left on device: a line lost";
  const std::size_t first = o.text.find(refused);
  ASSERT_NE(first, std::string::npos) << o.text;
  EXPECT_EQ(o.text.find(refused, first + 1), std::string::npos) << "said once\n" << o.text;
  EXPECT_NE(o.text.find("--log-json '/dev/full': 5 of 5 lines lost"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("stopping (finished) after 5 estimates"), std::string::npos) << o.text;
  fs::remove(rec);
}

// SIGTERM is blocked from main's first instruction: one sent during the start (the face and landmark models load
// for ~1 s) waits in the signalfd and ends the daemon cleanly once its loop runs.
TEST(FacelightdTool, ASigtermDuringTheStartEndsItCleanly) {
  if (!landmarkModelPresent()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path rec = noFaceReplay("early-term", 600), sock = temp("early-term.sock");
  Child d;
  const auto started = std::chrono::steady_clock::now();
  spawn(d, {FACELIGHTD, "--replay", rec.string(), "--replay-pace", "recorded", "--socket", sock.string()});
  // Until main's first instruction (exec and the dynamic loader: 20-50 ms here, more on a loaded machine) SIGTERM
  // still has its default action, which no code of facelightd can change: send it as soon as the mask shows it
  // blocked, at the very start of main, before the command line is parsed and the models load.
  // The mask alone is not proof that main runs: a library's constructor may block every signal for a moment while
  // it starts its threads (liblttng-ust, which Debian's libcamera pulls in, does) and then restore the mask. Main's
  // first lines block SIGTERM and open the signalfd: wait for both.
  auto sigtermBlocked = [&] {
    bool blocked = false;
    std::ifstream status("/proc/" + std::to_string(d.pid) + "/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("SigBlk:", 0) == 0)
        blocked = ((std::stoull(line.substr(7), nullptr, 16) >> (SIGTERM - 1)) & 1) != 0;
    if (!blocked) return false;
    std::error_code ec;
    for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(d.pid) + "/fd", ec))
      if (fs::read_symlink(fd.path(), ec).string() == "anon_inode:[signalfd]") return true;
    return false;
  };
  while (!sigtermBlocked() && std::chrono::steady_clock::now() - started < std::chrono::seconds(2))
    std::this_thread::yield();
  ASSERT_TRUE(sigtermBlocked()) << "SIGTERM not blocked 2 s after the start";
  ASSERT_EQ(::kill(d.pid, SIGTERM), 0);
  const auto sentAfter = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started);
  const std::optional<int> rc = d.waitFor(std::chrono::seconds(3));
  ASSERT_TRUE(rc.has_value()) << "still running 3 s after SIGTERM\n" << d.text();
  EXPECT_EQ(*rc, 0) << "SIGTERM sent " << sentAfter.count() << " ms after the start\n" << d.text();
  EXPECT_NE(d.text().find("stopping (SIGTERM)"), std::string::npos) << d.text();
  EXPECT_FALSE(fs::exists(sock));
  fs::remove(rec);
}

TEST(FacelightdTool, SystemdAcceptsTheUnitAndItsUsers) {
  if (runCommand("command -v systemd-analyze").rc != 0) GTEST_SKIP() << "systemd-analyze is not installed";
  // The unit as installed, its ExecStart pointed at the binary just built (verify checks it is executable).
  std::ifstream in(kSource / "systemd/facelightd.service");
  std::stringstream s;
  s << in.rdbuf();
  const std::string unit = std::regex_replace(s.str(), std::regex("/usr/bin/facelightd"), FACELIGHTD);
  const fs::path dir = temp("unit");
  fs::create_directories(dir);
  std::ofstream(dir / "facelightd.service") << unit;
  Output o = runCommand("systemd-analyze verify " + (dir / "facelightd.service").string());
  EXPECT_EQ(o.rc, 0) << o.text;
  EXPECT_EQ(o.text, "") << "systemd-analyze verify warned";
  o = runCommand("systemd-analyze security --offline=yes " + (dir / "facelightd.service").string());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(o.text, m, std::regex("Overall exposure level for facelightd.service: ([0-9.]+)")))
      << o.text;
  EXPECT_LE(std::stod(m[1]), 2.0) << "the unit's hardening regressed:\n" << o.text;
  fs::remove_all(dir);
  if (runCommand("command -v systemd-sysusers").rc == 0) {
    o = runCommand("systemd-sysusers --dry-run " + (kSource / "systemd/facelight.sysusers.conf").string());
    EXPECT_EQ(o.rc, 0) << o.text;
  }
}
