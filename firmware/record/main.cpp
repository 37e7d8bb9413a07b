// facelight-record: records camera streams (live V4L2 devices, a fake V4L2 device backed by a recording, or a
// re-cut of a recording) into the facelight recording format (docs/recording-format.md), with size and duration
// limits. A full disk is a refusal — the file stays valid up to its last whole record — never a crash.
//
//   facelight-record --out run.flrec --device /dev/video0:front --device /dev/video2:back --format YUYV
//                    --size 640x480 --fps 30 --metadata session.json --max-seconds 600 --max-bytes 4G
//   facelight-record --out cut.flrec --replay run.flrec --from 10 --to 20       (re-cut, all streams + IMU + GPIO)
//   facelight-record --out hil.flrec --fake-from run.flrec --frames 100         (through the real capture code)
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "facelight/core/checked.hpp"
#include "facelight/core/sync.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
#include "facelight/drivers/v4l2/fake_device.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;
using namespace facelight::drivers::v4l2;

namespace {

std::atomic<bool> gStop{false};
extern "C" void onSignal(int) { gStop.store(true); }

constexpr int kExitOk = 0, kExitUsage = 2, kExitRefused = 3, kExitFailed = 4;

Result<std::uint64_t> parseBytes(const std::string& s) {
  if (s.empty()) return makeError("--max-bytes: empty");
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (...) {
    return makeError("--max-bytes: '" + s + "' is not a size");
  }
  const std::string unit = s.substr(pos);
  double mult = 1;
  if (unit == "K" || unit == "k")
    mult = 1024.0;
  else if (unit == "M")
    mult = 1024.0 * 1024;
  else if (unit == "G")
    mult = 1024.0 * 1024 * 1024;
  else if (!unit.empty())
    return makeError("--max-bytes: unknown unit '" + unit + "' (K, M, G)");
  if (!(v > 0)) return makeError("--max-bytes: '" + s + "' is not positive");
  // Checked: a double beyond 2^64 converted to an integer is undefined behaviour (it wrapped to a tiny limit).
  const auto bytes = checked::toU64(v * mult);
  if (!bytes) return makeError("--max-bytes: '" + s + "' does not fit in 64 bits");
  return *bytes;
}

Result<std::uint32_t> parseFourcc(const std::string& s) {
  if (s == "NV12M") return fourcc::kNv12M;
  if (s == "GRAY8" || s == "GREY") return fourcc::kGrey;
  if (s.size() != 4) return makeError("--format: '" + s + "' is not a fourcc (YUYV, MJPG, NV12, NV12M, GREY)");
  return makeFourcc(s[0], s[1], s[2], s[3]);
}

/// A bounded hand-off from capture threads to the writer thread. When full, the capture thread waits, holding
/// its buffers: the device's pool is the back-pressure and what it then drops is counted by its sequence numbers.
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity) {}
  bool push(Frame f) {
    Lock lock(m_);
    notFull_.wait(lock, [&]() FL_REQUIRES(m_) { return q_.size() < capacity_ || closed_; });
    if (closed_) return false;
    q_.push_back(std::move(f));
    notEmpty_.notifyOne();
    return true;
  }
  std::optional<Frame> pop(std::chrono::milliseconds timeout) {
    Lock lock(m_);
    if (!notEmpty_.waitFor(lock, timeout, [&]() FL_REQUIRES(m_) { return !q_.empty() || closed_; }) || q_.empty())
      return std::nullopt;
    Frame f = std::move(q_.front());
    q_.pop_front();
    notFull_.notifyOne();
    return f;
  }
  void close() {
    Lock lock(m_);
    closed_ = true;
    notFull_.notifyAll();
    notEmpty_.notifyAll();
  }

 private:
  Mutex m_;
  CondVar notFull_, notEmpty_;
  std::deque<Frame> q_ FL_GUARDED_BY(m_);
  std::size_t capacity_;
  bool closed_ FL_GUARDED_BY(m_) = false;
};

int finish(RecordingWriter& w, const std::string& out, const std::string& why) {
  (void)w.close();  // the final sync: a failure shows in the state below (the destructor's would go unreported)
  const WriterState st = w.state();
  std::printf("facelight-record: %s: %llu records, %llu bytes, %s%s%s\n", out.c_str(),
              static_cast<unsigned long long>(w.recordsWritten()), static_cast<unsigned long long>(w.bytesWritten()),
              std::string(toString(st)).c_str(), why.empty() ? "" : ": ", why.c_str());
  if (st == WriterState::DiskFull) {
    std::fprintf(stderr, "facelight-record: refused: the disk is full. %s\n", w.stateMessage().c_str());
    return kExitRefused;
  }
  if (st == WriterState::Failed) {
    std::fprintf(stderr, "facelight-record: write failed: %s\n", w.stateMessage().c_str());
    return kExitFailed;
  }
  return kExitOk;
}

/// Writes one frame; returns false when the writer refuses further records.
bool writeFrame(RecordingWriter& w, const Frame& f) {
  Status s = w.writeFrame(f);
  return s.ok();
}

int recordReplay(RecordingWriter& w, const std::string& in, double from_s, double to_s, const std::string& out) {
  auto r = RecordingReader::open(in);
  if (!r) {
    std::fprintf(stderr, "facelight-record: %s\n", r.error().message.c_str());
    return kExitFailed;
  }
  const auto& rec = **r;
  if (rec.truncation()) std::fprintf(stderr, "facelight-record: note: %s\n", rec.truncation()->c_str());
  // A newer minor's file is re-cut into this version: what this reader does not know is not copied (said here).
  if (rec.versionNote()) std::fprintf(stderr, "facelight-record: note: %s\n", rec.versionNote()->c_str());
  for (const auto& p : rec.problems()) std::fprintf(stderr, "facelight-record: note: %s\n", p.message.c_str());
  std::optional<Timestamp> first;
  auto inRange = [&](Timestamp t) {
    if (!first) first = t;
    const double rel = static_cast<double>(checked::diffSat(t, *first).count()) * 1e-9;  // the file's stamps
    return rel >= from_s && (to_s <= 0 || rel <= to_s);
  };
  std::uint64_t skipped = 0;
  for (const RecordRef& ref : rec.records()) {
    if (gStop.load()) break;
    Status s;
    switch (ref.type) {
      case RecordType::Metadata: {
        const auto p = rec.payload(ref);
        s = w.writeMetadata({reinterpret_cast<const char*>(p.data()), p.size()});
        break;
      }
      case RecordType::Frame: {
        auto f = rec.frame(ref);
        if (!f) {
          ++skipped;
          std::fprintf(stderr, "facelight-record: skipped: %s\n", f.error().message.c_str());
          continue;
        }
        if (!inRange(f->info.stamp)) continue;
        std::vector<FramePlane> planes;
        for (std::size_t i = 0; i < f->planes.size(); ++i)
          planes.push_back({f->planes[i].data(), f->planes[i].size(), f->info.format.planes[i].stride, -1, 0});
        s = w.writeFrame(f->info, planes);
        break;
      }
      case RecordType::Imu: {
        auto m = rec.imu(ref);
        if (!m) {
          ++skipped;
          continue;
        }
        if (!inRange(m->stamp)) continue;
        s = w.writeImu(*m);
        break;
      }
      case RecordType::Gpio: {
        auto g = rec.gpio(ref);
        if (!g) {
          ++skipped;
          continue;
        }
        if (!inRange(g->stamp)) continue;
        s = w.writeGpio(*g);
        break;
      }
      case RecordType::Event: {
        auto e = rec.event(ref);
        if (!e) {
          ++skipped;
          continue;
        }
        s = w.writeEvent(*e);
        break;
      }
      default: continue;  // a newer minor version's record type: not ours to copy
    }
    if (!s) break;
  }
  return finish(w, out, skipped ? std::to_string(skipped) + " undecodable records skipped" : "");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-record: record camera streams into a facelight recording"};
  std::string out, replay, fakeFrom, fakeStream, metadataPath, formatName = "YUYV", size = "640x480", maxBytesText;
  std::vector<std::string> devices;
  bool overwrite = false, dmabuf = false;
  double maxSeconds = 0, from_s = 0, to_s = 0;
  std::uint32_t fps = 30, buffers = 4, syncEvery = 0;
  std::uint64_t maxFrames = 0;
  std::uint32_t synthetic = 0;
  app.add_option("--out,-o", out, "recording to create (refuses to overwrite unless --overwrite)")->required();
  app.add_flag("--overwrite", overwrite, "replace an existing file");
  app.add_option("--device,-d", devices, "V4L2 device to record, PATH[:STREAM] (repeatable), e.g. /dev/video0:front");
  app.add_option("--replay", replay, "re-cut an existing recording (all streams, IMU, GPIO, events)");
  app.add_option("--fake-from", fakeFrom,
                 "record through the real capture code from a fake V4L2 device playing this recording");
  app.add_option("--synthetic", synthetic,
                 "record N synthetic frames of --format/--size through a fake V4L2 device and the real capture code");
  app.add_option("--fake-stream", fakeStream, "stream of --fake-from to play (default: the first)");
  app.add_option("--format", formatName, "pixel format for live devices: YUYV, MJPG, NV12, NV12M, GREY");
  app.add_option("--size", size, "frame size WxH for live devices");
  app.add_option("--fps", fps, "frame rate for live devices");
  app.add_option("--buffers", buffers, "V4L2 buffers per device");
  app.add_flag("--dmabuf", dmabuf, "export buffers as DMABUF (exercises VIDIOC_EXPBUF)");
  app.add_option("--metadata", metadataPath, "session metadata JSON file (board, intrinsics, extrinsics, site)");
  app.add_option("--max-bytes", maxBytesText, "stop before the file passes this size (K/M/G suffixes)");
  app.add_option("--max-seconds", maxSeconds, "stop after this much sensor time");
  app.add_option("--frames", maxFrames, "stop after this many frames (all streams together)");
  app.add_option("--from", from_s, "with --replay: first second to keep (relative to the first record)");
  app.add_option("--to", to_s, "with --replay: last second to keep (0 = to the end)");
  app.add_option("--sync-every", syncEvery, "fdatasync after this many records (0 = leave it to the OS)");
  CLI11_PARSE(app, argc, argv);

  const int sources =
      (devices.empty() ? 0 : 1) + (replay.empty() ? 0 : 1) + (fakeFrom.empty() ? 0 : 1) + (synthetic == 0 ? 0 : 1);
  if (sources != 1) {
    std::fprintf(stderr,
                 "facelight-record: give exactly one of --device (repeatable), --replay, --fake-from, --synthetic\n");
    return kExitUsage;
  }
  WriterLimits limits;
  if (!maxBytesText.empty()) {
    auto b = parseBytes(maxBytesText);
    if (!b) {
      std::fprintf(stderr, "facelight-record: %s\n", b.error().message.c_str());
      return kExitUsage;
    }
    limits.maxBytes = *b;
  }
  if (!(maxSeconds >= 0)) {  // NaN too
    std::fprintf(stderr, "facelight-record: --max-seconds must not be negative\n");
    return kExitUsage;
  }
  limits.maxDuration = *checked::secondsSat(maxSeconds);  // 1e300 s: no limit in practice, not an overflow
  limits.syncEveryRecords = syncEvery;

  std::string metadata;
  if (!metadataPath.empty()) {
    std::ifstream f(metadataPath);
    if (!f) {
      std::fprintf(stderr, "facelight-record: %s: cannot read metadata\n", metadataPath.c_str());
      return kExitUsage;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    metadata = ss.str();
    try {
      const auto parsed = nlohmann::json::parse(metadata);
      if (!parsed.is_object()) throw nlohmann::json::type_error::create(302, "metadata must be a JSON object", nullptr);
    } catch (const nlohmann::json::exception& e) {
      std::fprintf(stderr, "facelight-record: %s: not JSON: %s\n", metadataPath.c_str(), e.what());
      return kExitUsage;
    }
  }

  auto sink = openFileSink(out, overwrite);
  if (!sink) {
    std::fprintf(stderr, "facelight-record: %s\n", sink.error().message.c_str());
    return kExitRefused;
  }
  auto writer = RecordingWriter::create(std::move(sink.value()), limits);
  if (!writer) {
    std::fprintf(stderr, "facelight-record: refused: %s\n", writer.error().message.c_str());
    return kExitRefused;
  }
  RecordingWriter& w = **writer;
  if (!metadata.empty()) (void)w.writeMetadata(metadata);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  if (!replay.empty()) return recordReplay(w, replay, from_s, to_s, out);

  // Capture sources: live devices or the fake device, all through V4l2Capture.
  struct Source {
    std::unique_ptr<V4l2Capture> capture;
    std::string stream;
  };
  std::vector<Source> srcs;
  if (synthetic > 0) {
    auto code = parseFourcc(formatName);
    int width = 0, height = 0;
    if (!code || std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2 || isCompressed(*code)) {
      std::fprintf(stderr, "facelight-record: --synthetic needs a raw --format and --size WxH\n");
      return kExitUsage;
    }
    const FrameFormat ff = rawFormat(*code, width, height);
    if (Status st = ff.validate(); !st) {
      std::fprintf(stderr, "facelight-record: %s\n", st.error().message.c_str());
      return kExitUsage;
    }
    std::vector<OwnedFrame> feed;
    const Timestamp t0 = monotonicNow();
    const auto period = std::chrono::nanoseconds(1'000'000'000 / std::max<std::uint32_t>(fps, 1));
    for (std::uint32_t i = 0; i < synthetic; ++i)
      feed.push_back(makeSyntheticFrame(ff, "front", i, checked::plusSat(t0, period * static_cast<std::int64_t>(i))));
    FakeDeviceConfig dc;
    dc.multiplanar = ff.planes.size() > 1;
    auto io = FakeV4l2Io::fromFrames(std::move(feed), dc);
    if (!io) {
      std::fprintf(stderr, "facelight-record: %s\n", io.error().message.c_str());
      return kExitFailed;
    }
    V4l2Config cfg;
    cfg.device = dc.path;
    cfg.fourcc = ff.fourcc;
    cfg.width = width;
    cfg.height = height;
    cfg.bufferCount = buffers;
    cfg.exportDmabuf = dmabuf;
    srcs.push_back({std::make_unique<V4l2Capture>(*io, cfg), cfg.stream});
    if (maxFrames == 0) maxFrames = synthetic;
  } else if (!fakeFrom.empty()) {
    auto r = RecordingReader::open(fakeFrom);
    if (!r) {
      std::fprintf(stderr, "facelight-record: %s\n", r.error().message.c_str());
      return kExitFailed;
    }
    if ((*r)->versionNote()) std::fprintf(stderr, "facelight-record: note: %s\n", (*r)->versionNote()->c_str());
    if (metadata.empty())
      if (auto m = (*r)->metadata()) (void)w.writeMetadata(*m);
    FakeDeviceConfig dc;
    const auto streams = (*r)->streams();
    const std::string stream = fakeStream.empty() ? (streams.empty() ? "" : streams.front()) : fakeStream;
    auto probe = FakeV4l2Io::fromRecording(*r, stream, dc);
    if (!probe) {  // a two-plane stream needs the multi-planar API
      dc.multiplanar = true;
      probe = FakeV4l2Io::fromRecording(*r, stream, dc);
    }
    if (!probe) {
      std::fprintf(stderr, "facelight-record: %s\n", probe.error().message.c_str());
      return kExitFailed;
    }
    const FrameFormat ff = (*probe)->feedFormat();
    V4l2Config cfg;
    cfg.device = dc.path;
    cfg.stream = stream;
    cfg.fourcc = ff.fourcc;
    cfg.width = ff.width;
    cfg.height = ff.height;
    cfg.bufferCount = buffers;
    cfg.exportDmabuf = dmabuf;
    srcs.push_back({std::make_unique<V4l2Capture>(*probe, cfg), stream});
    if (maxFrames == 0) maxFrames = (*probe)->feedSize();
  } else {
    auto code = parseFourcc(formatName);
    int width = 0, height = 0;
    if (!code || std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2) {
      std::fprintf(stderr, "facelight-record: bad --format or --size (WxH)\n");
      return kExitUsage;
    }
    for (const std::string& d : devices) {
      V4l2Config cfg;
      const auto colon = d.find(':');
      cfg.device = d.substr(0, colon);
      cfg.stream = colon == std::string::npos ? cfg.device : d.substr(colon + 1);
      cfg.fourcc = *code;
      cfg.width = width;
      cfg.height = height;
      cfg.fps = fps;
      cfg.bufferCount = buffers;
      cfg.exportDmabuf = dmabuf;
      if (Status s = validate(cfg); !s) {
        std::fprintf(stderr, "facelight-record: %s\n", s.error().message.c_str());
        return kExitUsage;
      }
      srcs.push_back({std::make_unique<V4l2Capture>(linuxV4l2Io(), cfg), cfg.stream});
    }
  }
  for (Source& s : srcs)
    if (Status st = s.capture->start(); !st) {
      std::fprintf(stderr, "facelight-record: %s\n", st.error().message.c_str());
      return kExitFailed;
    }

  BoundedQueue queue(2);
  std::vector<std::thread> threads;
  std::atomic<int> running{static_cast<int>(srcs.size())};
  for (Source& s : srcs) {
    threads.emplace_back([&, cap = s.capture.get()] {
      while (!gStop.load()) {
        NextFrame n = cap->next(std::chrono::milliseconds(200));
        if (n.status == NextStatus::Frame) {
          if (!queue.push(std::move(n.frame))) break;
        } else if (n.status == NextStatus::Failed || n.status == NextStatus::EndOfStream) {
          std::fprintf(stderr, "facelight-record: %s: %s\n", cap->name().c_str(), n.message.c_str());
          break;
        } else if (n.status == NextStatus::Disconnected) {
          std::fprintf(stderr, "facelight-record: %s\n", n.message.c_str());
        }
      }
      --running;
    });
  }
  std::uint64_t frames = 0;
  std::string why;
  while (!gStop.load()) {
    auto f = queue.pop(std::chrono::milliseconds(100));
    if (!f) {
      if (running.load() == 0) {
        why = "all sources ended";
        break;
      }
      continue;
    }
    if (!writeFrame(w, *f)) break;
    for (Source& s : srcs)
      for (SourceEvent& e : s.capture->takeEvents())
        if (!w.writeEvent({s.stream, std::move(e)})) break;
    if (maxFrames != 0 && ++frames >= maxFrames) {
      why = std::to_string(frames) + " frames";
      break;
    }
  }
  if (gStop.load() && why.empty()) why = "interrupted";
  gStop.store(true);
  queue.close();
  for (auto& t : threads) t.join();
  for (Source& s : srcs) {
    const FrameSourceStats st = s.capture->stats();
    std::printf("facelight-record: %s: %llu frames, %llu dropped, %llu corrupt, %llu stalls, %llu disconnects\n",
                s.capture->name().c_str(), static_cast<unsigned long long>(st.frames),
                static_cast<unsigned long long>(st.dropped), static_cast<unsigned long long>(st.corrupt),
                static_cast<unsigned long long>(st.stalls), static_cast<unsigned long long>(st.disconnects));
    s.capture->stop();
  }
  return finish(w, out, why);
}
