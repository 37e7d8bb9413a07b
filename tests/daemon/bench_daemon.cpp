// The daemon's own costs on one core, beside bench_face's (detection, landmarks) and bench_light's (the
// estimator): one front-path step on a 640x480 frame (a detection frame, and the amortised step with detection
// every N frames), and a whole hardware-in-the-loop replay through the threads (capture, IMU + AHRS at 200 Hz,
// estimation, lossless) in frames per second of wall time. Frames: a yaleb-dev crop centred in 640x480. And the
// diagnostics socket: ping round trips one after another, alone and with 50 silent clients holding connections.
#include <benchmark/benchmark.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "../recording/null_sink.hpp"
#include "facelight/daemon/daemon.hpp"
#include "facelight/daemon/diagnostics.hpp"
#include "facelight/daemon/snapshot.hpp"
#include "facelight/drivers/recording/imu_replay_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/face/image_convert.hpp"
#include "replay_fixture.hpp"

namespace facelight::daemon {
namespace {

namespace fs = std::filesystem;

const cv::Mat* frame() {
  static const cv::Mat f = [] {
    const cv::Mat crop =
        cv::imread((fs::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev/yaleB05/yaleB05_P00A+020E+10.pgm").string(),
                   cv::IMREAD_GRAYSCALE);
    if (crop.empty()) return cv::Mat();
    auto p = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
    return p ? *p : cv::Mat();
  }();
  return f.empty() ? nullptr : &f;
}

std::unique_ptr<FrontPath> makePath(int detectEvery) {
  auto landmarks = face::DlibLandmarkModel::load();
  auto model = loadFaceModelFile((fs::path(FACELIGHT_SOURCE_DIR) / "assets/face_model.flfm").string());
  if (!landmarks || !model) return nullptr;
  FrontPathSettings s;
  s.inputGamma = 1.0;
  s.tracker.detectEvery = detectEvery;
  auto p = FrontPath::create(*landmarks, std::move(*model), s);
  return p ? std::move(*p) : nullptr;
}

// The same frame in colour: a skin-like tint per channel (B, G, R), as a colour front camera gives it.
const cv::Mat* colourFrame() {
  static const cv::Mat f = [] {
    if (!frame()) return cv::Mat();
    cv::Mat bgr;
    cv::cvtColor(*frame(), bgr, cv::COLOR_GRAY2BGR);
    cv::multiply(bgr, cv::Scalar(0.75, 0.93, 1.0), bgr);
    return bgr;
  }();
  return f.empty() ? nullptr : &f;
}

// args: detect every N frames (1: every frame is a detection frame); 1: the colour frame (the per-channel fits of
// the light's colour run too), 0: gray.
void BM_FrontPathStep(benchmark::State& state) {
  auto path = makePath(static_cast<int>(state.range(0)));
  if (!frame() || !path) return state.SkipWithError("yaleb-dev, the face model or dlib's landmark model absent");
  const bool colour = state.range(1) != 0;
  const cv::Mat& img = colour ? *colourFrame() : *frame();
  const ImageView v{img.data, img.cols, img.rows, img.step[0], colour ? PixelFormat::Bgr8 : PixelFormat::Gray8};
  geo::DeviceOrientation o;
  std::uint32_t seq = 0;
  std::size_t lights = 0;
  for (auto _ : state) {
    const FrontResult r = path->process(v, Timestamp{std::chrono::milliseconds(33 * seq)}, seq, o, std::nullopt);
    ++seq;
    lights += r.front.valid ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["valid"] = benchmark::Counter(static_cast<double>(lights) / static_cast<double>(seq));
}
BENCHMARK(BM_FrontPathStep)->Args({1, 0})->Args({10, 0})->Args({10, 1})->Unit(benchmark::kMillisecond);

// What reading the face in colour costs before the front path: a 640x480 front frame as the camera delivers it,
// to the view the estimator reads (daemon::frameView). arg: 0 MJPEG to gray (a grey front camera), 1 MJPEG to
// BGR, 2 YUYV to BGR, 3 NV12 to BGR (4 YUYV in place: the gray path's zero cost, for scale).
void BM_FrontFrameView(benchmark::State& state) {
  if (!colourFrame()) return state.SkipWithError("yaleb-dev absent");
  const int kind = static_cast<int>(state.range(0));
  const cv::Mat& bgr = *colourFrame();
  std::vector<std::uint8_t> bytes;
  drivers::FrameInfo info;
  if (kind <= 1) {
    cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
    info.format.fourcc = drivers::fourcc::kMjpeg;
    info.format.width = bgr.cols;
    info.format.height = bgr.rows;
  } else if (kind == 3) {
    cv::Mat yuv;
    cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV_I420);  // I420's planes: Y, U, V; NV12 interleaves U, V
    bytes.assign(yuv.data, yuv.data + static_cast<std::size_t>(bgr.cols * bgr.rows));
    const std::size_t q = static_cast<std::size_t>(bgr.cols * bgr.rows / 4);
    const std::uint8_t* u = yuv.data + bgr.cols * bgr.rows;
    for (std::size_t i = 0; i < q; ++i) bytes.push_back(u[i]), bytes.push_back(u[q + i]);
    info.format = drivers::recording::rawFormat(drivers::fourcc::kNv12, bgr.cols, bgr.rows);
  } else {
    bytes.assign(static_cast<std::size_t>(bgr.cols * bgr.rows * 2), 128);  // the conversion's cost is its size's
    info.format = drivers::recording::rawFormat(drivers::fourcc::kYuyv, bgr.cols, bgr.rows);
  }
  const std::uint32_t stride = kind <= 1 ? 0u : static_cast<std::uint32_t>(kind == 3 ? bgr.cols : 2 * bgr.cols);
  const auto f = drivers::Frame::make(info, {drivers::FramePlane{bytes.data(), bytes.size(), stride, -1, 0}}, nullptr);
  cv::Mat decoded;
  const bool colour = kind >= 1 && kind <= 3;
  for (auto _ : state) {
    const ImageView v = frameView(f, decoded, colour, colour);
    if (!v.data) return state.SkipWithError("unreadable frame");
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_FrontFrameView)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

// The whole daemon over a 60-frame recording (2 s of 30 fps and 200 Hz IMU), as fast as the estimator goes.
void BM_DaemonReplay(benchmark::State& state) {
  if (!frame() || !makePath(10))
    return state.SkipWithError("yaleb-dev, the face model or dlib's landmark model absent");
  hil::ReplaySpec spec;
  spec.gray = *frame();
  spec.frames = 60;
  const fs::path file = fs::temp_directory_path() / ("facelight-bench-" + std::to_string(::getpid()) + ".flrec");
  if (!hil::writeReplay(file, spec).ok()) return state.SkipWithError("cannot write the recording");
  std::uint64_t frames = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto reader = drivers::recording::RecordingReader::open(file.string());
    drivers::recording::ReplayOptions ro;
    ro.stream = "front";
    DaemonSources src;
    auto front = drivers::recording::ReplayFrameSource::create(*reader, ro);
    if (!front) return state.SkipWithError(front.error().message.c_str());
    src.front = std::move(*front);
    src.imu = std::make_unique<drivers::recording::ImuReplaySource>(*reader);
    DaemonSettings ds;
    ds.losslessFrames = true;
    Daemon d(std::move(src), makePath(10), ds);
    state.ResumeTiming();
    if (!d.start().ok()) return state.SkipWithError("daemon did not start");
    while (!d.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    d.requestStop();
    d.join();
    frames += d.estimates();
  }
  fs::remove(file);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DaemonReplay)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// What a `snapshot` request costs the estimation thread: one 640x480 gray frame drawn with a face and the lit ball
// (the PNG is encoded and written on the diagnostics thread).
void BM_DrawFrontSnapshot(benchmark::State& state) {
  cv::Mat gray(480, 640, CV_8UC1, cv::Scalar(90));
  const ImageView view{gray.data, gray.cols, gray.rows, gray.step[0], PixelFormat::Gray8};
  FrontResult r;
  r.faceFound = true;
  FaceObservation f;
  f.box = {220, 140, 200, 220};
  for (int i = 0; i < 68; ++i) f.landmarks.emplace_back(240 + 2.5 * i, 200 + (i % 17) * 8);
  r.face = f;
  r.front.valid = true;
  r.front.lights.push_back({Vec3(0.5, -0.3, -0.8).normalized(), 1.0, 0.1, 0.8});
  for (auto& ch : r.front.ambient.channel) ch[0] = 0.3;
  for (auto _ : state) benchmark::DoNotOptimize(drawFrontSnapshot(view, r));
}
BENCHMARK(BM_DrawFrontSnapshot)->Unit(benchmark::kMillisecond);

// What a recording costs each capture thread per frame: the copy of a 640x480 YUYV frame off the pool's buffer and
// its hand-off to the writer thread (here into a sink that keeps nothing, so the disk is not what is measured). Each
// offer waits, untimed, for the writer to take the last one, as a camera's 33 ms between frames would: so every frame
// is copied (a queue over its bound is a drop, which copies nothing).

void BM_RecorderOffer(benchmark::State& state) {
  std::vector<std::uint8_t> pixels(640 * 480 * 2, 77);
  drivers::FrameInfo info;
  info.stream = "front";
  info.format = drivers::recording::rawFormat(drivers::fourcc::kYuyv, 640, 480);
  const drivers::Frame frame =
      drivers::Frame::make(info, {drivers::FramePlane{pixels.data(), pixels.size(), 1280, -1, 0}}, nullptr);
  RecorderSettings settings;
  settings.dir = "unused";
  SessionRecorder rec(settings);
  if (!rec.start(std::make_unique<drivers::recording::NullSink>(), "{}").ok()) state.SkipWithError("cannot start");
  std::uint64_t offered = 0;
  for (auto _ : state) {
    rec.offer(frame);
    ++offered;
    state.PauseTiming();
    while (rec.status()->frames["front"] < offered) std::this_thread::yield();
    state.ResumeTiming();
  }
  auto summary = rec.stop();
  if (summary) {
    state.counters["written"] = static_cast<double>(summary->frames["front"]);
    state.counters["dropped"] = static_cast<double>(summary->dropped["front"]);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * pixels.size()));
}
BENCHMARK(BM_RecorderOffer)->Unit(benchmark::kMicrosecond);

// The diagnostics server with the daemon's ping answer, serving on a thread of its own.
struct PingServer {
  std::string path;
  std::unique_ptr<DiagnosticsServer> server;
  std::thread thread;
  PingServer() : path((fs::temp_directory_path() / ("facelight-bench-diag-" + std::to_string(::getpid()))).string()) {
    auto s = DiagnosticsServer::open(path, [](std::string_view r) {
      return r == "ping" ? std::string("{\"pong\":true}") : std::string("{\"error\":\"unknown\"}");
    });
    if (!s) return;
    server = std::move(*s);
    thread = std::thread([this] { server->serve(); });
  }
  ~PingServer() {
    if (server) server->stop();
    if (thread.joinable()) thread.join();
  }
  PingServer(const PingServer&) = delete;
  PingServer& operator=(const PingServer&) = delete;
};

// `n` connections that never say anything, each opened again as soon as the server drops it at its deadline, so that
// n are held all the time (as a hostile or broken client would).
class SilentCrowd {
 public:
  SilentCrowd(const std::string& path, int n) : path_(path), fds_(static_cast<std::size_t>(n), -1) {
    for (int& fd : fds_) fd = connectOne();
    if (n > 0) thread_ = std::thread([this] { keep(); });
  }
  ~SilentCrowd() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int fd : fds_)
      if (fd >= 0) ::close(fd);
  }
  SilentCrowd(const SilentCrowd&) = delete;
  SilentCrowd& operator=(const SilentCrowd&) = delete;
  [[nodiscard]] bool allConnected() const {
    return std::all_of(fds_.begin(), fds_.end(), [](int fd) { return fd >= 0; });
  }
  [[nodiscard]] std::uint64_t reconnects() const { return reconnects_; }

 private:
  int connectOne() const {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path_.c_str());
    if (fd >= 0 && ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) return fd;
    if (fd >= 0) ::close(fd);
    return -1;
  }
  void keep() {
    std::vector<pollfd> p(fds_.size());
    while (!stop_) {
      for (std::size_t i = 0; i < fds_.size(); ++i) p[i] = {fds_[i], POLLIN, 0};
      if (::poll(p.data(), p.size(), 10) <= 0) continue;
      for (std::size_t i = 0; i < fds_.size(); ++i)
        if (p[i].revents != 0) {  // dropped by the server: hold another
          ::close(fds_[i]);
          fds_[i] = connectOne();
          ++reconnects_;
        }
    }
  }
  std::string path_;
  std::vector<int> fds_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> reconnects_{0};
  std::thread thread_;
};

// arg: silent clients holding connections meanwhile. Counters: round trips per second, and each ping's p50 / p99 /
// max in microseconds.
void BM_DiagnosticsPing(benchmark::State& state) {
  PingServer srv;
  if (!srv.server) return state.SkipWithError("cannot open the diagnostics socket");
  SilentCrowd crowd(srv.path, static_cast<int>(state.range(0)));
  if (!crowd.allConnected()) return state.SkipWithError("the silent clients could not all connect");
  std::vector<double> us;
  us.reserve(1 << 16);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = diagnosticsRequest(srv.path, "ping", std::chrono::seconds(2));
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (!r) return state.SkipWithError(r.error().message.c_str());
  }
  std::sort(us.begin(), us.end());
  const auto at = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * us.size()))]; };
  state.counters["pings_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["p50_us"] = at(0.50);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = us.back();
  state.counters["silent_reconnects"] = static_cast<double>(crowd.reconnects());
}
BENCHMARK(BM_DiagnosticsPing)->Arg(0)->Arg(50)->UseRealTime()->MinTime(3.0)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace facelight::daemon
BENCHMARK_MAIN();
