// Recording throughput (writer into a file under /tmp, and into memory: the format's own cost), reader indexing
// (mmap + CRC of every record), and replay throughput (as fast as possible, zero-copy frames out of the map).
#include <benchmark/benchmark.h>
#include <sys/uio.h>
#include <unistd.h>

#include <filesystem>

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

OwnedFrame frameOf(int w, int h) {
  return makeSyntheticFrame(rawFormat(fourcc::kYuyv, w, h), "front", 0, Timestamp{Duration{0}});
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

void BM_RecordToFile(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  OwnedFrame f = frameOf(w, h);
  auto planes = f.planes();
  const fs::path path = fs::temp_directory_path() / ("fl-bench-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  auto wr = RecordingWriter::create(std::move(openFileSink(path.string()).value())).value();
  std::uint32_t seq = 0;
  for (auto _ : state) {
    f.info.sequence = seq;
    f.info.stamp = Timestamp{Duration{std::int64_t{seq++} * 33'000'000}};
    if (!wr->writeFrame(f.info, planes)) state.SkipWithError("write");
    if (wr->bytesWritten() > (512u << 20)) {  // keep /tmp use bounded
      state.PauseTiming();
      wr.reset();
      fs::remove(path);
      wr = RecordingWriter::create(std::move(openFileSink(path.string()).value())).value();
      state.ResumeTiming();
    }
  }
  wr.reset();
  fs::remove(path);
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

}  // namespace

BENCHMARK(BM_RecordToMemory)->Args({640, 480})->Args({1920, 1080});
BENCHMARK(BM_RecordToFile)->Args({640, 480})->Args({1920, 1080})->UseRealTime();
BENCHMARK(BM_ReaderOpenAndVerify)->Args({640, 480})->Args({1920, 1080})->UseRealTime();
BENCHMARK(BM_ReplayAsFastAsPossible)->Args({640, 480})->Args({1920, 1080});
BENCHMARK_MAIN();
