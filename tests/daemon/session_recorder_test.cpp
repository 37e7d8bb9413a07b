// SessionRecorder: what the daemon records is read back by the project's own RecordingReader (the oracle), byte for
// byte; a slow disk costs the live path dropped recording frames (counted), never a wait; a full disk or a size
// limit ends the recording by itself with a valid file; bad requests are refused by name.
#include "facelight/daemon/session_recorder.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <future>
#include <mutex>

#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/synthetic.hpp"

using namespace facelight;
using namespace facelight::daemon;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;
namespace fs = std::filesystem;

namespace {

/// Bytes in memory; a full disk (ENOSPC) past `capacity`; with `gate`, every append after the header waits until
/// the test opens it (a disk that has stalled).
class TestSink final : public ByteSink {
 public:
  struct Shared {
    std::vector<std::uint8_t> bytes;
    std::mutex m;
    std::condition_variable cv;
    bool gated = false;
    int waiting = 0;  ///< appends blocked at the gate
    void open() {
      std::lock_guard lock(m);
      gated = false;
      cv.notify_all();
    }
    bool waitForBlockedAppend() {
      std::unique_lock lock(m);
      return cv.wait_for(lock, std::chrono::seconds(10), [&] { return waiting > 0; });
    }
  };
  explicit TestSink(Shared* s, std::size_t capacity = SIZE_MAX) : s_(s), capacity_(capacity) {}
  Status append(std::span<const iovec> iov) override {
    std::unique_lock lock(s_->m);
    if (!s_->bytes.empty() && s_->gated) {
      ++s_->waiting;
      s_->cv.notify_all();
      s_->cv.wait(lock, [&] { return !s_->gated; });
      --s_->waiting;
    }
    std::size_t n = 0;
    for (const iovec& v : iov) n += v.iov_len;
    if (s_->bytes.size() + n > capacity_) {
      errno_ = ENOSPC;
      return makeError("test sink: " + std::string(std::strerror(ENOSPC)));
    }
    for (const iovec& v : iov) {
      const auto* p = static_cast<const std::uint8_t*>(v.iov_base);
      s_->bytes.insert(s_->bytes.end(), p, p + v.iov_len);
    }
    return {};
  }
  int lastErrno() const override { return errno_; }
  Status sync() override { return {}; }
  std::uint64_t size() const override {
    std::lock_guard lock(s_->m);
    return s_->bytes.size();
  }
  std::string name() const override { return "test-sink"; }

 private:
  Shared* s_;
  std::size_t capacity_;
  int errno_ = 0;
};

/// A camera frame in its own memory (the pool's buffer stands for it): stream, sequence, a pattern by sequence.
struct TestFrame {
  std::vector<std::uint8_t> pixels;
  Frame frame;
};
TestFrame makeFrame(const std::string& stream, std::uint32_t sequence, int width = 32, int height = 8) {
  TestFrame t;
  FrameInfo info;
  info.stream = stream;
  info.format = rawFormat(fourcc::kGrey, width, height, 16);  // a padded stride
  info.stamp = Timestamp{std::chrono::milliseconds(1000 + 33 * sequence)};
  info.sequence = sequence;
  info.controls.exposure_us = 2000 + static_cast<std::int32_t>(sequence);
  const std::uint32_t stride = info.format.planes[0].stride;
  t.pixels.resize(std::size_t{stride} * static_cast<std::size_t>(height));
  for (std::size_t i = 0; i < t.pixels.size(); ++i) t.pixels[i] = static_cast<std::uint8_t>(i * 7 + sequence * 31);
  t.frame = Frame::make(info, {FramePlane{t.pixels.data(), t.pixels.size(), stride, -1, 0}}, nullptr);
  return t;
}

ImuSample imuAt(std::int64_t ms) {
  ImuSample s;
  s.stamp = Timestamp{std::chrono::milliseconds(ms)};
  s.accel_mps2 = Vec3(0.1, 9.8, 0.2 + 1e-3 * static_cast<double>(ms));
  s.gyro_radps = Vec3(0.01, -0.02, 0.03);
  s.mag_uT = Vec3(20, -5, -40);
  s.hasAccel = s.hasGyro = s.hasMag = true;
  return s;
}

RecorderSettings memorySettings(std::size_t queueBytes = std::size_t{64} << 20) {
  RecorderSettings s;
  s.dir = "/nonexistent-not-used";  // the sink is given: the folder is not touched
  s.queueBytes = queueBytes;
  return s;
}

std::shared_ptr<const RecordingReader> readBack(const TestSink::Shared& shared) {
  auto r = RecordingReader::fromBytes(shared.bytes, "recorded");
  EXPECT_TRUE(r.ok()) << (r ? "" : r.error().message);
  return r ? *r : nullptr;
}

}  // namespace

TEST(SessionRecorder, WhatIsOfferedIsReadBackByteForByte) {
  TestSink::Shared shared;
  SessionRecorder rec(memorySettings());
  EXPECT_FALSE(rec.recording());
  auto started = rec.start(std::make_unique<TestSink>(&shared), R"({"recorded_by":"test"})");
  ASSERT_TRUE(started.ok()) << started.error().message;
  EXPECT_TRUE(rec.recording());
  std::vector<TestFrame> frames;
  for (std::uint32_t i = 0; i < 6; ++i) frames.push_back(makeFrame(i % 2 ? "back" : "front", i));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    rec.offer(imuAt(1000 + 33 * static_cast<std::int64_t>(i)));
    rec.offer(frames[i].frame);
  }
  rec.offer(GpioEvent{Timestamp{std::chrono::milliseconds(1100)}, "snapshot", GpioEdge::Rising});
  rec.offer(StreamEvent{
      "front", {SourceEventKind::FrameDropped, Timestamp{std::chrono::milliseconds(1120)}, 2, "front: 2 frames lost"}});
  auto summary = rec.stop();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_FALSE(rec.recording());
  EXPECT_FALSE(summary->open);
  EXPECT_EQ(summary->state, "stopped");
  EXPECT_EQ(summary->frames.at("front"), 3u);
  EXPECT_EQ(summary->frames.at("back"), 3u);
  EXPECT_TRUE(summary->dropped.empty());
  EXPECT_EQ(summary->imuSamples, 6u);
  EXPECT_EQ(summary->gpioEvents, 1u);
  EXPECT_EQ(summary->sourceEvents, 1u);
  EXPECT_EQ(summary->records, 1u + 6 + 6 + 1 + 1);  // metadata first
  EXPECT_EQ(summary->bytes, shared.bytes.size());
  EXPECT_NEAR(summary->seconds, 0.165, 1e-9);  // 1000 ms … 1165 ms

  auto reader = readBack(shared);
  ASSERT_TRUE(reader);
  EXPECT_FALSE(reader->truncation());
  EXPECT_EQ(reader->metadata().value_or(""), R"({"recorded_by":"test"})");
  const auto frameRefs = reader->recordsOfType(RecordType::Frame);
  ASSERT_EQ(frameRefs.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto f = reader->frame(reader->records()[frameRefs[i]]);
    ASSERT_TRUE(f.ok()) << f.error().message;
    const FrameInfo& want = frames[i].frame.info();
    EXPECT_EQ(f->info.stream, want.stream);
    EXPECT_EQ(f->info.sequence, want.sequence);
    EXPECT_EQ(f->info.stamp, want.stamp);
    EXPECT_EQ(f->info.format, want.format);
    EXPECT_EQ(f->info.controls, want.controls);
    ASSERT_EQ(f->planes.size(), 1u);
    EXPECT_TRUE(std::equal(f->planes[0].begin(), f->planes[0].end(), frames[i].pixels.begin(), frames[i].pixels.end()))
        << "frame " << i;
  }
  const auto imuRefs = reader->recordsOfType(RecordType::Imu);
  ASSERT_EQ(imuRefs.size(), 6u);
  auto s3 = reader->imu(reader->records()[imuRefs[3]]);
  ASSERT_TRUE(s3.ok());
  EXPECT_EQ(s3->stamp, imuAt(1099).stamp);
  EXPECT_EQ(s3->accel_mps2, imuAt(1099).accel_mps2);
  auto g = reader->gpio(reader->records()[reader->recordsOfType(RecordType::Gpio).at(0)]);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->line, "snapshot");
  auto e = reader->event(reader->records()[reader->recordsOfType(RecordType::Event).at(0)]);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->event.count, 2u);
  EXPECT_EQ(e->event.detail, "front: 2 frames lost");
}

TEST(SessionRecorder, NothingIsTakenWhileNotRecordingNorAfterTheStop) {
  TestSink::Shared shared;
  SessionRecorder rec(memorySettings());
  TestFrame before = makeFrame("front", 0);
  rec.offer(before.frame);  // not recording: ignored
  ASSERT_TRUE(rec.start(std::make_unique<TestSink>(&shared), "").ok());
  TestFrame during = makeFrame("front", 1);
  rec.offer(during.frame);
  ASSERT_TRUE(rec.stop().ok());
  TestFrame after = makeFrame("front", 2);
  rec.offer(after.frame);
  auto reader = readBack(shared);
  ASSERT_TRUE(reader);
  const auto refs = reader->recordsOfType(RecordType::Frame);
  ASSERT_EQ(refs.size(), 1u);
  EXPECT_EQ(reader->frame(reader->records()[refs[0]])->info.sequence, 1u);
  EXPECT_FALSE(reader->metadata());  // none given, none written
  EXPECT_EQ(before.frame.useCount(), 1) << "the recorder must not keep the pool's buffer";
  EXPECT_EQ(during.frame.useCount(), 1) << "the recorder must not keep the pool's buffer";
}

TEST(SessionRecorder, ASlowDiskDropsRecordingFramesAndNeverHoldsTheCaptureThread) {
  TestSink::Shared shared;
  const TestFrame probe = makeFrame("front", 0);
  const std::size_t frameBytes = probe.pixels.size();
  SessionRecorder rec(memorySettings(2 * frameBytes));  // room for two frames in the queue
  ASSERT_TRUE(rec.start(std::make_unique<TestSink>(&shared), "").ok());
  {
    std::lock_guard lock(shared.m);
    shared.gated = true;  // the disk stalls from now on
  }
  std::vector<TestFrame> frames;
  for (std::uint32_t i = 0; i < 10; ++i) frames.push_back(makeFrame("front", i));
  rec.offer(frames[0].frame);
  ASSERT_TRUE(shared.waitForBlockedAppend()) << "the writer never reached the disk";
  // The writer is stuck in its write of frame 0: the capture thread's offers must all return at once.
  auto offers = std::async(std::launch::async, [&] {
    for (std::size_t i = 1; i < frames.size(); ++i) rec.offer(frames[i].frame);
  });
  ASSERT_EQ(offers.wait_for(std::chrono::seconds(10)), std::future_status::ready)
      << "offer() waited for a stalled disk";
  auto during = rec.status();
  ASSERT_TRUE(during);
  EXPECT_TRUE(during->open);
  EXPECT_EQ(during->dropped.at("front"), 7u);  // 1 in the write, 2 queued, 7 left out
  shared.open();
  auto summary = rec.stop();
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->frames.at("front"), 3u);
  EXPECT_EQ(summary->dropped.at("front"), 7u);
  auto reader = readBack(shared);
  ASSERT_TRUE(reader);
  std::vector<std::uint32_t> sequences;
  for (std::size_t i : reader->recordsOfType(RecordType::Frame))
    sequences.push_back(reader->frame(reader->records()[i])->info.sequence);
  EXPECT_EQ(sequences, (std::vector<std::uint32_t>{0, 1, 2}));  // the gap 3..9 is in the sequence numbers
}

TEST(SessionRecorder, AFullDiskEndsTheRecordingByItselfWithAValidFile) {
  TestSink::Shared shared;
  const TestFrame probe = makeFrame("front", 0, 320, 40);
  // The header, the metadata and about two and a half frames fit.
  const std::size_t capacity = 200 + probe.pixels.size() * 5 / 2;
  SessionRecorder rec(memorySettings());
  ASSERT_TRUE(rec.start(std::make_unique<TestSink>(&shared, capacity), R"({"a":1})").ok());
  {
    std::lock_guard lock(shared.m);
    shared.gated = true;  // all six are queued (or in the first write) before the disk takes any
  }
  std::vector<TestFrame> frames;
  for (std::uint32_t i = 0; i < 6; ++i) {
    frames.push_back(makeFrame("front", i, 320, 40));
    rec.offer(frames.back().frame);
  }
  ASSERT_TRUE(shared.waitForBlockedAppend());
  shared.open();
  // The writer refuses on the third frame and ends the recording: wait for it to say so.
  for (int i = 0; i < 1000 && rec.recording(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_FALSE(rec.recording());
  for (int i = 0; i < 1000 && rec.status()->open; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  auto st = rec.status();
  ASSERT_TRUE(st);
  EXPECT_FALSE(st->open);
  EXPECT_EQ(st->state, "disk-full");
  EXPECT_NE(st->message.find("No space"), std::string::npos) << st->message;
  EXPECT_EQ(st->frames.at("front"), 2u);
  EXPECT_EQ(st->dropped.at("front"), 4u);  // the refused one and the three after it
  auto summary = rec.stop();               // collects it
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->state, "disk-full");
  auto reader = readBack(shared);
  ASSERT_TRUE(reader);
  EXPECT_FALSE(reader->truncation()) << "a refused record must leave no partial record";
  EXPECT_EQ(reader->recordsOfType(RecordType::Frame).size(), 2u);
  // A new recording can start after it.
  TestSink::Shared next;
  EXPECT_TRUE(rec.start(std::make_unique<TestSink>(&next), "").ok());
}

TEST(SessionRecorder, ASizeLimitEndsTheRecordingComplete) {
  TestSink::Shared shared;
  const TestFrame probe = makeFrame("front", 0, 320, 40);
  RecorderSettings s = memorySettings();
  s.limits.maxBytes = 100 + probe.pixels.size() * 3 / 2;
  SessionRecorder rec(s);
  ASSERT_TRUE(rec.start(std::make_unique<TestSink>(&shared), "").ok());
  std::vector<TestFrame> frames;
  for (std::uint32_t i = 0; i < 4; ++i) {
    frames.push_back(makeFrame("front", i, 320, 40));
    rec.offer(frames.back().frame);
  }
  for (int i = 0; i < 1000 && rec.status()->open; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  auto summary = rec.stop();
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->state, "limit-reached");
  EXPECT_EQ(summary->frames.at("front"), 1u);
  EXPECT_LE(summary->bytes, s.limits.maxBytes);
}

TEST(SessionRecorder, BadRequestsAreRefusedByName) {
  RecorderSettings off;
  SessionRecorder none(off);
  EXPECT_FALSE(none.enabled());
  auto r = none.start("a.flrec", "");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("--record-dir"), std::string::npos) << r.error().message;

  const fs::path dir = fs::temp_directory_path() / ("facelight-rec-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  RecorderSettings s;
  s.dir = dir / "recordings";                // made on the first start
  s.keepFreeBytes = std::uint64_t{1} << 20;  // whatever /tmp holds on the test machine
  SessionRecorder rec(s);
  EXPECT_FALSE(rec.stop().ok()) << "stop without a recording";
  // Names from a request become a file name and JSON text: not UTF-8, control characters or too long are refused
  // (issue 26, break 2), and the refusal shows the bytes escaped.
  const std::string tooLong(256, 'n');
  for (const char* bad : {"", "..", "../escape.flrec", "sub/a.flrec", "\xff\xfe", "a\xc0\xaf.flrec",
                          "\xed\xa0\x80.flrec", "line\nbreak.flrec", "tab\t.flrec", "del\x7f", tooLong.c_str()}) {
    auto b = rec.start(bad, "");
    EXPECT_FALSE(b.ok()) << bad;
    if (!b.ok()) {
      EXPECT_NE(b.error().message.find("file name"), std::string::npos) << b.error().message;
    }
  }
  {
    auto b = rec.start("\xff\xfe", "");
    ASSERT_FALSE(b.ok());
    EXPECT_NE(b.error().message.find("'\\xff\\xfe'"), std::string::npos) << b.error().message;
  }
  EXPECT_FALSE(SessionRecorder::badName("caf\xc3\xa9-\xe2\x98\x80.flrec")) << "UTF-8 names are names";
  EXPECT_FALSE(SessionRecorder::badName(std::string(255, 'n')));
  auto first = rec.start("a.flrec", "{}");
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_EQ(*first, (dir / "recordings" / "a.flrec").string());
  // No size limit set: the disk's free space above what a recording leaves is the limit.
  const auto limit = rec.status()->limitBytes;
  EXPECT_GT(limit, 0u);
  EXPECT_LE(limit, fs::space(dir).capacity - s.keepFreeBytes);
  auto twice = rec.start("b.flrec", "{}");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.error().message.find("already recording to"), std::string::npos) << twice.error().message;
  EXPECT_FALSE(fs::exists(dir / "recordings" / "b.flrec"));
  ASSERT_TRUE(rec.stop().ok());
  auto again = rec.start("a.flrec", "{}");  // never over an existing recording
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("refusing to overwrite"), std::string::npos) << again.error().message;
  auto reader = RecordingReader::open((dir / "recordings" / "a.flrec").string());
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ((*reader)->metadata().value_or(""), "{}");
  // A disk without room for it (asked to leave more than it has) refuses, and makes no file.
  RecorderSettings full = s;
  full.keepFreeBytes = fs::space(dir).capacity;
  SessionRecorder cramped(full);
  auto none2 = cramped.start("c.flrec", "{}");
  ASSERT_FALSE(none2.ok());
  EXPECT_NE(none2.error().message.find("nothing to record into"), std::string::npos) << none2.error().message;
  EXPECT_FALSE(fs::exists(dir / "recordings" / "c.flrec"));
  // A size limit smaller than the room is kept.
  RecorderSettings small = s;
  small.limits.maxBytes = 1 << 20;
  SessionRecorder bounded(small);
  ASSERT_TRUE(bounded.start("d.flrec", "{}").ok());
  EXPECT_EQ(bounded.status()->limitBytes, 1u << 20);
  ASSERT_TRUE(bounded.stop().ok());
  // A start whose metadata cannot be written (here: larger than the size limit) is refused, and leaves no file
  // behind to take the name.
  RecorderSettings tiny = s;
  tiny.limits.maxBytes = 256;
  SessionRecorder cannot(tiny);
  auto refused = cannot.start("e.flrec", "{\"board_toml\": \"" + std::string(1000, 'x') + "\"}");
  ASSERT_FALSE(refused.ok());
  EXPECT_FALSE(fs::exists(dir / "recordings" / "e.flrec")) << refused.error().message;
  EXPECT_FALSE(cannot.recording());
  ASSERT_TRUE(cannot.start("e.flrec", "{}").ok()) << "the name is free again";
  ASSERT_TRUE(cannot.stop().ok());
  fs::remove_all(dir);
}
