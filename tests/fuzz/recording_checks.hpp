#pragma once
// The checks both recording fuzzers run on one input (fuzz_recording_reader: raw bytes; fuzz_recording_structured:
// well-formed, CRC-valid recordings from its custom mutator): the reader (strict and tolerant), every payload
// decoder, and every replay source driven to its end — each frame stream once straight, once looping and once paced
// (its stamp arithmetic), seeks to recorded and extreme stamps, the IMU source (ImuReplaySource, the reorder check),
// the GPIO replay, and the fake V4L2 device fed by each stream under the real V4l2Capture, looping (what
// facelight-record --fake-from runs; its own SequenceTracker and loop stamps). Nothing may crash, hang, leak or read
// outside the input; errors must name the file and an offset.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <span>
#include <string>

#include "facelight/drivers/recording/imu_replay_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
#include "facelight/drivers/v4l2/fake_device.hpp"

namespace facelight::fuzz {

inline void checkFrameSource(const std::shared_ptr<const drivers::recording::RecordingReader>& reader,
                             drivers::recording::ReplayOptions options) {
  using namespace drivers;
  using namespace drivers::recording;
  options.poolSize = 2;
  auto src = ReplayFrameSource::create(reader, options);
  if (!src.ok()) return;
  ReplayFrameSource& s = **src;
  if (!s.start().ok()) return;
  (void)s.format().describe();
  (void)s.name();
  const std::size_t frames = s.frameCount();
  const std::size_t limit = options.pace == ReplayPace::Recorded ? 4 : (options.loop ? 2 * frames + 3 : frames + 2);
  Frame held;  // one frame held while the next is taken: the pool's back-pressure path
  for (std::size_t i = 0; i < limit; ++i) {
    NextFrame n = s.next(std::chrono::milliseconds(0));
    if (n.status == NextStatus::EndOfStream || n.status == NextStatus::Failed) break;
    if (n.status != NextStatus::Frame) continue;
    (void)n.frame.image();
    (void)n.frame.info().format.describe();
    held = n.frame;
  }
  held = Frame();
  (void)s.takeEvents();
  (void)s.stats();
  if (frames == 0) return;
  (void)s.seekToFrame(frames / 2);
  (void)s.seekToFrame(frames);
  (void)s.seek(s.frameStamp(frames - 1));
  (void)s.seek(Timestamp{Duration{std::numeric_limits<std::int64_t>::min()}});
  (void)s.next(std::chrono::milliseconds(0));
  (void)s.seek(Timestamp{Duration{std::numeric_limits<std::int64_t>::max()}});
  (void)s.next(std::chrono::milliseconds(0));
  (void)s.takeEvents();
}

/// facelight-record --fake-from: the stream through the fake device and the real capture code, for two laps.
inline void checkFakeDevice(const std::shared_ptr<const drivers::recording::RecordingReader>& reader,
                            const std::string& stream) {
  using namespace drivers;
  using namespace drivers::v4l2;
  FakeDeviceConfig dc;
  dc.loop = true;
  auto io = FakeV4l2Io::fromRecording(reader, stream, dc);
  if (!io) {  // a two-plane stream needs the multi-planar API
    dc.multiplanar = true;
    io = FakeV4l2Io::fromRecording(reader, stream, dc);
  }
  if (!io) return;
  const FrameFormat ff = (*io)->feedFormat();
  const V4l2Config cfg{.device = dc.path,
                       .stream = stream,
                       .fourcc = ff.fourcc,
                       .width = ff.width,
                       .height = ff.height,
                       .bufferCount = 2};
  V4l2Capture capture(*io, cfg);
  if (!capture.start()) return;
  for (std::size_t i = 0; i < 2 * (*io)->feedSize() + 2; ++i) {
    NextFrame n = capture.next(std::chrono::milliseconds(0));
    if (n.status == NextStatus::Frame) (void)n.frame.image();
    if (n.status == NextStatus::Failed || n.status == NextStatus::Disconnected) break;
  }
  (void)capture.takeEvents();
  capture.stop();
}

inline void checkRecording(const std::uint8_t* data, std::size_t size) {
  using namespace drivers;
  using namespace drivers::recording;
  const std::span<const std::uint8_t> bytes(data, size);
  auto strict = RecordingReader::fromBytes(bytes, "fuzz", {.strict = true});
  if (!strict.ok() && strict.error().message.find("fuzz") == std::string::npos) std::abort();  // names the file
  auto r = RecordingReader::fromBytes(bytes, "fuzz");
  if (!r.ok()) return;
  const RecordingReader& rec = **r;
  for (const ReadProblem& p : rec.problems())
    if (p.message.find("byte offset") == std::string::npos) std::abort();  // says where
  for (const RecordRef& ref : rec.records()) {
    if (ref.payloadOffset() + ref.length > size) std::abort();
    switch (ref.type) {
      case RecordType::Frame: {
        auto f = rec.frame(ref);
        if (f.ok()) {
          for (const auto& p : f->planes)
            if (p.data() < data || p.data() + p.size() > data + size) std::abort();
          (void)f->info.format.describe();
        }
        break;
      }
      case RecordType::Imu: (void)rec.imu(ref); break;
      case RecordType::Gpio: (void)rec.gpio(ref); break;
      case RecordType::Event: (void)rec.event(ref); break;
      default: break;
    }
  }
  (void)rec.metadata();
  (void)rec.versionNote();
  (void)rec.truncation();
  const auto streams = rec.streams();
  checkFrameSource(*r, {});  // the first stream
  for (std::size_t i = 0; i < streams.size() && i < 2; ++i) checkFrameSource(*r, {.stream = streams[i], .loop = true});
  checkFrameSource(*r, {.pace = ReplayPace::Recorded, .speed = kMaxReplaySpeed});
  for (std::size_t i = 0; i < streams.size() && i < 2; ++i) checkFakeDevice(*r, streams[i]);
  ImuReplaySource imu(*r);
  (void)imu.describe();
  for (std::size_t i = 0; i < 2 * 65536; ++i) {
    const ImuRead read = imu.next(Duration{0});
    if (read.status == ImuReadStatus::EndOfStream || read.status == ImuReadStatus::Timeout) break;
  }
  imu.seek(Timestamp{Duration{std::numeric_limits<std::int64_t>::min()}});
  (void)imu.next(Duration{0});
  GpioReplay gpio(*r);
  while (gpio.next(std::chrono::nanoseconds(0))) {
  }
  gpio.seek(Timestamp{Duration{std::numeric_limits<std::int64_t>::max()}});
  ImuReplay paced(*r, ReplayPace::Recorded, kMaxReplaySpeed);
  for (int i = 0; i < 4; ++i) (void)paced.next(std::chrono::nanoseconds(0));
}

}  // namespace facelight::fuzz
