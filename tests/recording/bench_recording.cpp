// Recording throughput (writer into a file under /tmp, and into memory: the format's own cost), the cost of the
// writer's fsync policy on the thread that writes (30 fps frames paced on the wall clock into a real file, with and
// without the policy: time per frame and the worst stall of a frame whose write triggered the fdatasync), reader
// indexing, and replay throughput (as fast as possible, zero-copy frames out of the map).
#include <benchmark/benchmark.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "null_sink.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;
namespace fs = std::filesystem;

namespace {

OwnedFrame frameOf(int w, int h, std::uint32_t code = fourcc::kYuyv) {
  return makeSyntheticFrame(rawFormat(code, w, h), "front", 0, Timestamp{Duration{0}});
}

/// The writer's defaults (fdatasync every 1 s of wall time or 64 MiB) or no syncing at all (the OS decides).
WriterLimits policy(bool sync) {
  WriterLimits l;
  if (!sync) {
    l.syncInterval = Duration{0};
    l.syncEveryBytes = 0;
  }
  return l;
}

void BM_RecordToMemory(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  OwnedFrame f = frameOf(w, h);
  auto planes = f.planes();
  auto wr = RecordingWriter::create(std::make_unique<NullSink>()).value();
  std::uint32_t seq = 0;
  for (auto _ : state) {
    f.info.sequence = seq;
    f.info.stamp = Timestamp{Duration{std::int64_t{seq++} * 33'000'000}};
    if (!wr->writeFrame(f.info, planes)) state.SkipWithError("write");
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(planes[0].bytesUsed));
}

/// As fast as the disk takes them; range(2) = 1: with the writer's default fsync policy (here the 64 MiB bound
/// decides), 0: without.
void BM_RecordToFile(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const WriterLimits limits = policy(state.range(2) != 0);
  OwnedFrame f = frameOf(w, h);
  auto planes = f.planes();
  const fs::path path = fs::temp_directory_path() / ("fl-bench-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  auto wr = RecordingWriter::create(std::move(openFileSink(path.string()).value()), limits).value();
  std::uint32_t seq = 0;
  for (auto _ : state) {
    f.info.sequence = seq;
    f.info.stamp = Timestamp{Duration{std::int64_t{seq++} * 33'000'000}};
    if (!wr->writeFrame(f.info, planes)) state.SkipWithError("write");
    if (wr->bytesWritten() > (512u << 20)) {  // keep /tmp use bounded
      state.PauseTiming();
      wr.reset();
      fs::remove(path);
      wr = RecordingWriter::create(std::move(openFileSink(path.string()).value()), limits).value();
      state.ResumeTiming();
    }
  }
  wr.reset();
  fs::remove(path);
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(planes[0].bytesUsed));
}

/// The capture thread's view: one 640x480 frame (range(0): 0 YUYV, 614400 bytes; 1 GREY, 307200 bytes) every 33.3 ms
/// on the wall clock into a file on disk, for 10 s; only the writeFrame call is timed. range(1) = 1: the writer's
/// default fsync policy (fdatasync once a second), 0: none. Counters: worst_ms over every frame, sync_worst_ms and
/// sync_mean_ms over the frames whose write triggered the fdatasync, nosync_worst_ms over the others.
void BM_CaptureAt30FpsToFile(benchmark::State& state) {
  const std::uint32_t code = state.range(0) == 0 ? fourcc::kYuyv : fourcc::kGrey;
  const WriterLimits limits = policy(state.range(1) != 0);
  OwnedFrame f = frameOf(640, 480, code);
  auto planes = f.planes();
  const char* dir = std::getenv("FL_BENCH_DIR");  // a real disk (not tmpfs): fdatasync must have work to do
  const fs::path path =
      (dir ? fs::path(dir) : fs::temp_directory_path()) / ("fl-bench-paced-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  auto wr = RecordingWriter::create(std::move(openFileSink(path.string()).value()), limits).value();
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(1'000'000'000 / 30);
  auto due = Clock::now();
  double worst = 0, syncWorst = 0, syncSum = 0, nosyncWorst = 0;
  std::int64_t syncFrames = 0;
  std::uint32_t seq = 0;
  for (auto _ : state) {
    std::this_thread::sleep_until(due);
    due += period;
    f.info.sequence = seq;
    f.info.stamp = Timestamp{Duration{std::int64_t{seq++} * period.count()}};
    const std::uint64_t syncsBefore = wr->syncs();
    const auto t0 = Clock::now();
    if (!wr->writeFrame(f.info, planes)) state.SkipWithError("write");
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    worst = std::max(worst, s);
    if (wr->syncs() != syncsBefore) {
      ++syncFrames;
      syncSum += s;
      syncWorst = std::max(syncWorst, s);
    } else {
      nosyncWorst = std::max(nosyncWorst, s);
    }
  }
  if (!wr->close()) state.SkipWithError("close");
  wr.reset();
  fs::remove(path);
  state.counters["worst_ms"] = worst * 1e3;
  state.counters["nosync_worst_ms"] = nosyncWorst * 1e3;
  state.counters["syncs"] = static_cast<double>(syncFrames);
  state.counters["sync_worst_ms"] = syncWorst * 1e3;
  state.counters["sync_mean_ms"] = syncFrames ? syncSum / static_cast<double>(syncFrames) * 1e3 : 0.0;
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(planes[0].bytesUsed));
}

fs::path makeFile(int w, int h, int n) {
  const fs::path path =
      fs::temp_directory_path() / ("fl-bench-r-" + std::to_string(::getpid()) + "-" + std::to_string(w) + ".flrec");
  fs::remove(path);
  OwnedFrame f = frameOf(w, h);
  auto planes = f.planes();
  auto wr = RecordingWriter::create(std::move(openFileSink(path.string()).value())).value();
  for (int i = 0; i < n; ++i) {
    f.info.sequence = static_cast<std::uint32_t>(i);
    f.info.stamp = Timestamp{Duration{std::int64_t{i} * 33'000'000}};
    (void)wr->writeFrame(f.info, planes);
  }
  return path;
}

void BM_ReaderOpenAndVerify(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const fs::path path = makeFile(w, h, 60);
  std::uint64_t size = 0;
  for (auto _ : state) {
    auto r = RecordingReader::open(path.string());
    if (!r) state.SkipWithError("open");
    size = (*r)->fileSize();
    benchmark::DoNotOptimize(r);
  }
  fs::remove(path);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(size));
}

void BM_ReplayAsFastAsPossible(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const fs::path path = makeFile(w, h, 60);
  auto r = RecordingReader::open(path.string()).value();
  ReplayOptions o;
  o.loop = true;
  auto src = ReplayFrameSource::create(r, o).value();
  (void)src->start();
  std::uint64_t sum = 0;
  for (auto _ : state) {
    NextFrame n = src->next(std::chrono::milliseconds(10));
    if (n.status != NextStatus::Frame) {
      state.SkipWithError("no frame");
      break;
    }
    sum += n.frame.planes()[0].data[static_cast<std::size_t>(w)];
  }
  benchmark::DoNotOptimize(sum);
  fs::remove(path);
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(w) * h * 2);
}

/// Resident set (anonymous + file-backed pages mapped in), MiB, from /proc/self/status.
double rssMiB() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  double kb = 0;
  while (std::fgets(line, sizeof line, f)) {
    long v = 0;
    if (std::sscanf(line, "RssAnon: %ld", &v) == 1 || std::sscanf(line, "RssFile: %ld", &v) == 1) kb += v;
  }
  std::fclose(f);
  return kb / 1024.0;
}

/// The reader's memory on a large recording (FL_BENCH_LARGE=1 only: it writes ~500 MB, 814 640x480 YUYV frames, under
/// FL_BENCH_DIR or the temp dir). Counters, MiB of RSS above the start: after open, after frame() of every frame
/// record, after a replay source is made over it, after reading every record's payload (one byte per 4 KiB page), then
/// after releasePages() of every record, and the peak of a second walk that releases each record once read (as a replay
/// does once a frame is released).
void BM_ReaderRssLarge(benchmark::State& state) {
  const fs::path path = makeFile(640, 480, 814);
  double atOpen = 0, atDecoded = 0, atReplay = 0, atRead = 0, atReleased = 0, walkPeak = 0, fileMiB = 0;
  for (auto _ : state) {
    const double base = rssMiB();
    auto r = RecordingReader::open(path.string());
    if (!r) {
      state.SkipWithError("open");
      break;
    }
    fileMiB = static_cast<double>((*r)->fileSize()) / (1 << 20);
    atOpen = rssMiB() - base;
    for (const std::size_t i : (*r)->recordsOfType(RecordType::Frame))
      benchmark::DoNotOptimize((*r)->frame((*r)->records()[i]));
    atDecoded = rssMiB() - base;
    {
      auto src = ReplayFrameSource::create(*r);
      benchmark::DoNotOptimize(src);
      atReplay = rssMiB() - base;
    }
    std::uint64_t sum = 0;
    for (const RecordRef& ref : (*r)->records()) {
      const auto p = (*r)->payload(ref);
      for (std::size_t i = 0; i < p.size(); i += 4096) sum += p[i];
    }
    benchmark::DoNotOptimize(sum);
    atRead = rssMiB() - base;
    for (const RecordRef& ref : (*r)->records()) (*r)->releasePages(ref);
    atReleased = rssMiB() - base;
    std::size_t k = 0;
    for (const RecordRef& ref : (*r)->records()) {
      const auto p = (*r)->payload(ref);
      for (std::size_t i = 0; i < p.size(); i += 4096) sum += p[i];
      if (++k % 16 == 0) walkPeak = std::max(walkPeak, rssMiB() - base);  // with this record still resident
      (*r)->releasePages(ref);
    }
    benchmark::DoNotOptimize(sum);
  }
  fs::remove(path);
  state.counters["file_MiB"] = fileMiB;
  state.counters["rss_open_MiB"] = atOpen;
  state.counters["rss_frames_decoded_MiB"] = atDecoded;
  state.counters["rss_replay_create_MiB"] = atReplay;
  state.counters["rss_read_all_MiB"] = atRead;
  state.counters["rss_released_MiB"] = atReleased;
  state.counters["rss_walk_releasing_peak_MiB"] = walkPeak;
}

}  // namespace

BENCHMARK(BM_RecordToMemory)->Args({640, 480})->Args({1920, 1080});
BENCHMARK(BM_RecordToFile)
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->UseRealTime();
BENCHMARK(BM_CaptureAt30FpsToFile)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Iterations(300)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReaderOpenAndVerify)->Args({640, 480})->Args({1920, 1080})->UseRealTime();
BENCHMARK(BM_ReplayAsFastAsPossible)->Args({640, 480})->Args({1920, 1080});

int main(int argc, char** argv) {
  if (std::getenv("FL_BENCH_LARGE") != nullptr)
    benchmark::RegisterBenchmark("BM_ReaderRssLarge", BM_ReaderRssLarge)->Iterations(1)->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
