// Recording format: bit-exact round trips, truncation at every byte, corruption found and located, limits,
// disk-full refusals (an injected ENOSPC sink and the kernel's /dev/full), and the replay sources.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "facelight/core/checked.hpp"
#include "facelight/drivers/recording/imu_replay_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;
namespace fs = std::filesystem;

namespace {

/// An in-memory sink that fails with `failErrno` once it would pass `capacity` bytes (an injected full disk).
class MemorySink final : public ByteSink {
 public:
  explicit MemorySink(std::vector<std::uint8_t>* out, std::size_t capacity = SIZE_MAX, int failErrno = ENOSPC)
      : out_(out), capacity_(capacity), failErrno_(failErrno) {}
  Status append(std::span<const iovec> iov) override {
    std::size_t n = 0;
    for (const iovec& v : iov) n += v.iov_len;
    if (out_->size() + n > capacity_) {
      lastErrno_ = failErrno_;
      return makeError("memory sink: " + std::string(std::strerror(failErrno_)));
    }
    for (const iovec& v : iov) {
      const auto* p = static_cast<const std::uint8_t*>(v.iov_base);
      out_->insert(out_->end(), p, p + v.iov_len);
    }
    return {};
  }
  int lastErrno() const override { return lastErrno_; }
  Status sync() override {
    ++syncCalls;
    if (failSyncWith != 0) {
      lastErrno_ = failSyncWith;
      return makeError("memory sink: fdatasync: " + std::string(std::strerror(failSyncWith)));
    }
    return {};
  }
  std::uint64_t size() const override { return out_->size(); }
  std::string name() const override { return "memory"; }
  int failSyncWith = 0;  ///< errno every sync() fails with (0: syncs succeed)
  int syncCalls = 0;

 private:
  std::vector<std::uint8_t>* out_;
  std::size_t capacity_;
  int failErrno_;
  int lastErrno_ = 0;
};

Timestamp ms(std::int64_t v) { return Timestamp{std::chrono::milliseconds(v)}; }

std::vector<std::uint8_t> jpegBytes(int seed) {
  cv::Mat img(48, 64, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x * 4 + seed), uchar(y * 5), 128);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", img, out);
  return out;
}

struct Session {
  std::vector<OwnedFrame> frames;
  std::vector<ImuSample> imu;
  std::vector<GpioEvent> gpio;
  std::string metadata = R"({"board":"test","intrinsics":{"fx":500.5},"site":{"lat":37.9,"lon":23.7}})";
};

/// Frames of four layouts (padded YUYV, NV12 single buffer, NV12M two planes, MJPEG), IMU and GPIO interleaved.
Session makeSession(int n) {
  Session s;
  FrameFormat yuyv = rawFormat(fourcc::kYuyv, 32, 8, 64);
  FrameFormat nv12 = rawFormat(fourcc::kNv12, 16, 8, 0);
  FrameFormat nv12m = rawFormat(fourcc::kNv12M, 16, 6, 16);
  for (int i = 0; i < n; ++i) {
    s.frames.push_back(makeSyntheticFrame(yuyv, "front", static_cast<std::uint32_t>(i), ms(33 * i)));
    s.frames.push_back(
        makeSyntheticFrame(i % 2 ? nv12 : nv12m, "back", static_cast<std::uint32_t>(100 + i), ms(33 * i + 5)));
    OwnedFrame jpg;
    jpg.info.stream = "mjpeg";
    jpg.info.format = {fourcc::kMjpeg, 64, 48, {{0, 64 * 48 * 2}}};
    jpg.info.sequence = static_cast<std::uint32_t>(i);
    jpg.info.stamp = ms(33 * i + 7);
    jpg.planeBytes.push_back(jpegBytes(i));
    s.frames.push_back(std::move(jpg));
    ImuSample m;
    m.stamp = ms(33 * i + 1);
    m.accel_mps2 = {0.1 * i, -9.80665, 1e-300};
    m.gyro_radps = {std::numeric_limits<double>::denorm_min(), -0.0, 3.5};
    m.mag_uT = {22.5, -4.25, 40.0};
    m.hasAccel = m.hasGyro = true;
    m.hasMag = (i % 2) == 0;
    m.gyroSaturated = (i == 2);
    m.temperature_C = 31.25;
    s.imu.push_back(m);
    s.gpio.push_back({ms(33 * i + 2), i % 2 ? "snapshot" : "calibrate", i % 2 ? GpioEdge::Falling : GpioEdge::Rising});
  }
  return s;
}

/// Metadata, then the frames with an IMU sample and a GPIO edge after every third; `withEvents`: a source event after
/// every fourth frame too.
std::vector<std::uint8_t> writeSession(const Session& s, bool withEvents = false) {
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
  EXPECT_TRUE(w.ok());
  EXPECT_TRUE((*w)->writeMetadata(s.metadata).ok());
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto planes = s.frames[i].planes();
    EXPECT_TRUE((*w)->writeFrame(s.frames[i].info, planes).ok());
    if (i % 3 == 2) {
      EXPECT_TRUE((*w)->writeImu(s.imu[i / 3]).ok());
      EXPECT_TRUE((*w)->writeGpio(s.gpio[i / 3]).ok());
    }
    if (withEvents && i % 4 == 3) {
      EXPECT_TRUE(
          (*w)->writeEvent({"back", {SourceEventKind::FrameDropped, ms(33 * std::int64_t(i)), i, "drop"}}).ok());
    }
  }
  return bytes;
}

void expectSameFrame(const OwnedFrame& want, const FrameInfo& info,
                     const std::vector<std::span<const std::uint8_t>>& planes) {
  EXPECT_EQ(info.stream, want.info.stream);
  EXPECT_EQ(info.format, want.info.format);
  EXPECT_EQ(info.stamp, want.info.stamp);
  EXPECT_EQ(info.sequence, want.info.sequence);
  EXPECT_EQ(info.controls, want.info.controls);
  EXPECT_EQ(info.flags, want.info.flags);
  ASSERT_EQ(planes.size(), want.planeBytes.size());
  for (std::size_t p = 0; p < planes.size(); ++p) {
    ASSERT_EQ(planes[p].size(), want.planeBytes[p].size());
    EXPECT_EQ(0, std::memcmp(planes[p].data(), want.planeBytes[p].data(), planes[p].size())) << "plane " << p;
  }
}

bool sameDouble(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(Recording, RoundTripIsBitExact) {
  const Session s = makeSession(6);
  const auto bytes = writeSession(s);
  auto r = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& rec = **r;
  EXPECT_FALSE(rec.truncation());
  EXPECT_TRUE(rec.problems().empty());
  EXPECT_EQ(rec.metadata(), s.metadata);
  const auto frames = rec.recordsOfType(RecordType::Frame);
  ASSERT_EQ(frames.size(), s.frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto f = rec.frame(rec.records()[frames[i]]);
    ASSERT_TRUE(f.ok()) << f.error().message;
    expectSameFrame(s.frames[i], f->info, f->planes);
  }
  const auto imu = rec.recordsOfType(RecordType::Imu);
  ASSERT_EQ(imu.size(), s.imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i) {
    auto m = rec.imu(rec.records()[imu[i]]);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(m->stamp, s.imu[i].stamp);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(sameDouble(m->accel_mps2[k], s.imu[i].accel_mps2[k]));
      EXPECT_TRUE(sameDouble(m->gyro_radps[k], s.imu[i].gyro_radps[k]));  // -0.0 and denormals survive
      EXPECT_TRUE(sameDouble(m->mag_uT[k], s.imu[i].mag_uT[k]));
    }
    EXPECT_EQ(m->hasMag, s.imu[i].hasMag);
    EXPECT_EQ(m->gyroSaturated, s.imu[i].gyroSaturated);
    EXPECT_EQ(m->temperature_C, s.imu[i].temperature_C);
  }
  const auto gpio = rec.recordsOfType(RecordType::Gpio);
  ASSERT_EQ(gpio.size(), s.gpio.size());
  for (std::size_t i = 0; i < gpio.size(); ++i) {
    auto g = rec.gpio(rec.records()[gpio[i]]);
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(g->stamp, s.gpio[i].stamp);
    EXPECT_EQ(g->line, s.gpio[i].line);
    EXPECT_EQ(g->edge, s.gpio[i].edge);
  }
  EXPECT_EQ(rec.streams(), (std::vector<std::string>{"front", "back", "mjpeg"}));
}

TEST(Recording, FileWriterAndMappedReaderAgree) {
  const Session s = makeSession(3);
  const fs::path path = fs::temp_directory_path() / ("flrec-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  {
    auto sink = openFileSink(path.string());
    ASSERT_TRUE(sink.ok()) << sink.error().message;
    auto w = RecordingWriter::create(std::move(sink.value()), {.syncEveryRecords = 4});
    ASSERT_TRUE(w.ok());
    for (const auto& f : s.frames) ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
  }
  auto again = openFileSink(path.string());
  ASSERT_FALSE(again.ok());  // never overwrites a recording
  EXPECT_NE(again.error().message.find("refusing to overwrite"), std::string::npos);
  auto r = RecordingReader::open(path.string(), {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto frames = (*r)->recordsOfType(RecordType::Frame);
  ASSERT_EQ(frames.size(), s.frames.size());
  auto f = (*r)->frame((*r)->records()[frames.back()]);
  ASSERT_TRUE(f.ok());
  expectSameFrame(s.frames.back(), f->info, f->planes);
  fs::remove(path);
}

TEST(Recording, TruncationAtEveryByteOfTheLastRecordKeepsTheWholeOnes) {
  const Session s = makeSession(2);
  const auto bytes = writeSession(s);
  auto full = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
  ASSERT_TRUE(full.ok());
  const std::size_t n = (*full)->records().size();
  const RecordRef last = (*full)->records().back();
  for (std::size_t cut = last.offset + 1; cut < bytes.size(); ++cut) {
    auto r = RecordingReader::fromBytes(std::span(bytes).first(cut), "cut", {.strict = true});
    ASSERT_TRUE(r.ok()) << "cut at " << cut << ": " << r.error().message;
    ASSERT_EQ((*r)->records().size(), n - 1) << "cut at " << cut;
    ASSERT_TRUE((*r)->truncation().has_value());
    const std::string& msg = *(*r)->truncation();
    EXPECT_NE(msg.find("record #" + std::to_string(last.index)), std::string::npos) << msg;
    EXPECT_NE(msg.find("byte offset " + std::to_string(last.offset)), std::string::npos) << msg;
  }
  // Cut exactly at a record boundary: a valid, shorter recording, no message.
  auto r = RecordingReader::fromBytes(std::span(bytes).first(last.offset), "cut", {.strict = true});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->records().size(), n - 1);
  EXPECT_FALSE((*r)->truncation());
}

// ---- the cut test: a recording cut at every record boundary and inside every record, read and replayed -----------

namespace {

/// Where to cut inside a record of `length` payload bytes at `offset`: 1 byte into its header, mid-header, 1 byte
/// before the header's end, the header whole, 1 byte into the payload, mid-payload, 1 byte before the end.
std::vector<std::size_t> cutsInside(const RecordRef& r) {
  const std::size_t o = r.offset, p = r.payloadOffset(), end = p + r.length;
  std::vector<std::size_t> c = {o + 1, o + kRecordHeaderSize / 2, o + kRecordHeaderSize - 1, p};
  for (std::size_t v : {p + 1, p + r.length / 2, end - 1})
    if (v > p && v < end) c.push_back(v);
  std::sort(c.begin(), c.end());
  c.erase(std::unique(c.begin(), c.end()), c.end());
  return c;
}

/// Checks a reader of the first `cut` bytes against the whole file's reader: exactly the whole records before the
/// cut, byte-identical; truncation() naming the record cut and its offset; every frame stream and the IMU samples
/// replaying exactly those records.
void expectPrefix(const RecordingReader& full, const RecordingReader& r, std::size_t cut) {
  const auto& all = full.records();
  std::size_t whole = 0;
  while (whole < all.size() && all[whole].payloadOffset() + all[whole].length <= cut) ++whole;
  ASSERT_EQ(r.records().size(), whole);
  EXPECT_TRUE(r.problems().empty()) << r.problems().front().message;
  for (std::size_t i = 0; i < whole; ++i) {
    const RecordRef &a = r.records()[i], &b = all[i];
    ASSERT_EQ(a.offset, b.offset);
    ASSERT_EQ(a.index, b.index);
    ASSERT_EQ(a.type, b.type);
    ASSERT_EQ(a.length, b.length);
    const auto pa = r.payload(a), pb = full.payload(b);
    ASSERT_TRUE(std::equal(pa.begin(), pa.end(), pb.begin(), pb.end())) << "record " << i;
  }
  const bool atBoundary = whole == all.size() ? cut == full.fileSize() : cut == all[whole].offset;
  if (atBoundary) {
    EXPECT_FALSE(r.truncation()) << *r.truncation();
  } else {
    ASSERT_TRUE(r.truncation());
    const std::string& msg = *r.truncation();
    EXPECT_NE(msg.find("record #" + std::to_string(all[whole].index) + " at byte offset " +
                       std::to_string(all[whole].offset) + " "),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("read " + std::to_string(whole) + " whole records"), std::string::npos) << msg;
  }
  // Replays: each frame stream delivers exactly its whole frames, bit for bit; the IMU replay its whole samples.
  std::shared_ptr<const RecordingReader> shared(&r, [](const RecordingReader*) {});  // borrowed for the call
  for (const std::string stream : {"front", "back", "mjpeg"}) {
    std::vector<FrameRecordView> want;
    for (std::size_t i = 0; i < whole; ++i)
      if (all[i].type == RecordType::Frame)
        if (auto f = full.frame(all[i]); f && f->info.stream == stream) want.push_back(std::move(f.value()));
    auto src = ReplayFrameSource::create(shared, {.stream = stream});
    if (want.empty()) {
      ASSERT_FALSE(src.ok());
      EXPECT_NE(src.error().message.find("no decodable frames"), std::string::npos) << src.error().message;
      continue;
    }
    ASSERT_TRUE(src.ok()) << src.error().message;
    ASSERT_TRUE((*src)->start().ok());
    std::size_t k = 0;
    for (;;) {
      NextFrame n = (*src)->next(std::chrono::milliseconds(100));
      if (n.status == NextStatus::EndOfStream) break;
      ASSERT_EQ(n.status, NextStatus::Frame) << n.message;
      ASSERT_LT(k, want.size());
      EXPECT_EQ(n.frame.info().sequence, want[k].info.sequence);
      EXPECT_EQ(n.frame.info().stamp, want[k].info.stamp);
      ASSERT_EQ(n.frame.planes().size(), want[k].planes.size());
      for (std::size_t p = 0; p < want[k].planes.size(); ++p) {
        ASSERT_EQ(n.frame.planes()[p].bytesUsed, want[k].planes[p].size());
        EXPECT_EQ(0, std::memcmp(n.frame.planes()[p].data, want[k].planes[p].data(), want[k].planes[p].size()));
      }
      ++k;
    }
    EXPECT_EQ(k, want.size()) << stream;
    EXPECT_EQ((*src)->stats().corrupt, 0u);
  }
  std::vector<ImuSample> imuWant;
  for (std::size_t i = 0; i < whole; ++i)
    if (all[i].type == RecordType::Imu) imuWant.push_back(full.imu(all[i]).value());
  ImuReplay imu(shared);
  EXPECT_TRUE(imu.problems().empty());
  ASSERT_EQ(imu.size(), imuWant.size());
  for (const ImuSample& want : imuWant) {
    auto got = imu.next(std::chrono::milliseconds(0));
    ASSERT_TRUE(got);
    EXPECT_EQ(got->stamp, want.stamp);
    EXPECT_EQ(got->accel_mps2, want.accel_mps2);
    EXPECT_TRUE(sameDouble(got->gyro_radps[0], want.gyro_radps[0]));
  }
  EXPECT_FALSE(imu.next(std::chrono::milliseconds(0)));
}

}  // namespace

TEST(Recording, ACutAtEveryRecordBoundaryAndInsideEveryRecordReadsAndReplaysTheWholeRecordsBeforeIt) {
  const Session s = makeSession(4);
  const std::vector<std::uint8_t> bytes = writeSession(s, /*withEvents=*/true);
  auto full = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
  ASSERT_TRUE(full.ok());
  const auto& all = (*full)->records();
  ASSERT_EQ(all.size(), 1 + 12 + 4 + 4 + 3u);  // metadata, frames, IMU, GPIO, events
  for (RecordType t : {RecordType::Metadata, RecordType::Frame, RecordType::Imu, RecordType::Gpio, RecordType::Event})
    ASSERT_FALSE((*full)->recordsOfType(t).empty());

  // Inside the file header: a clear refusal (strict or not).
  for (std::size_t cut : {std::size_t{0}, std::size_t{1}, std::size_t{8}, kFileHeaderSize - 1})
    for (bool strict : {false, true}) {
      auto r = RecordingReader::fromBytes(std::span(bytes).first(cut), "cut", {.strict = strict});
      ASSERT_FALSE(r.ok()) << "cut at " << cut;
      EXPECT_NE(r.error().message.find("not a facelight recording: " + std::to_string(cut) + " bytes"),
                std::string::npos)
          << r.error().message;
    }

  std::vector<std::size_t> cuts = {kFileHeaderSize};  // the header alone: a recording of no records
  for (const RecordRef& r : all) {
    cuts.push_back(r.offset);
    for (std::size_t c : cutsInside(r)) cuts.push_back(c);
  }
  cuts.push_back(bytes.size());
  std::size_t checked = 0;
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE("cut at byte " + std::to_string(cut));
    // Tolerant and strict read a truncated file alike: the cut end is not corruption (docs/recording-format.md).
    for (bool strict : {false, true}) {
      auto r = RecordingReader::fromBytes(std::span(bytes).first(cut), "cut", {.strict = strict});
      ASSERT_TRUE(r.ok()) << r.error().message;
      expectPrefix(**full, **r, cut);
      if (HasFatalFailure()) return;
    }
    ++checked;
  }
  EXPECT_GE(checked, all.size() * 7);

  // A few through the file system (open: the file mapped), cut with truncate like a power cut leaves them.
  const fs::path path = fs::temp_directory_path() / ("flrec-cut-" + std::to_string(::getpid()) + ".flrec");
  const RecordRef& frame = all[(*full)->recordsOfType(RecordType::Frame)[5]];
  for (const std::size_t cut :
       {std::size_t{7}, frame.offset, frame.offset + 3, frame.payloadOffset() + frame.length / 2,
        all.back().payloadOffset() + all.back().length - 1, bytes.size()}) {
    SCOPED_TRACE("file cut at byte " + std::to_string(cut));
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    }
    fs::resize_file(path, cut);
    auto r = RecordingReader::open(path.string(), {.strict = true});
    if (cut < kFileHeaderSize) {
      ASSERT_FALSE(r.ok());
      EXPECT_NE(r.error().message.find(path.string() + ": not a facelight recording"), std::string::npos)
          << r.error().message;
      continue;
    }
    ASSERT_TRUE(r.ok()) << r.error().message;
    expectPrefix(**full, **r, cut);
  }
  fs::remove(path);
}

TEST(Recording, ChecksumCatchesEveryFlippedPayloadByteAndSaysWhere) {
  const Session s = makeSession(2);
  const auto clean = writeSession(s);
  auto full = RecordingReader::fromBytes(clean, "mem", {.strict = true});
  ASSERT_TRUE(full.ok());
  const RecordRef victim = (*full)->records()[3];
  for (std::size_t k = 4; k < kRecordHeaderSize + victim.length; k += 7) {
    auto bytes = clean;
    bytes[victim.offset + k] ^= 0x20;
    auto strict = RecordingReader::fromBytes(bytes, "bad", {.strict = true});
    ASSERT_FALSE(strict.ok()) << "flip at +" << k;
    EXPECT_NE(strict.error().message.find("byte offset " + std::to_string(victim.offset)), std::string::npos)
        << strict.error().message;
    EXPECT_NE(strict.error().message.find("record #" + std::to_string(victim.index)), std::string::npos);
    auto tolerant = RecordingReader::fromBytes(bytes, "bad");
    ASSERT_TRUE(tolerant.ok());
    ASSERT_EQ((*tolerant)->problems().size(), 1u) << "flip at +" << k;
    EXPECT_EQ((*tolerant)->problems()[0].offset, victim.offset);
    EXPECT_EQ((*tolerant)->records().size(), (*full)->records().size() - 1);  // only the damaged one is lost
    EXPECT_EQ((*tolerant)->records().back().offset, (*full)->records().back().offset);
  }
}

// ---- on-demand reading: open() indexes through pread, not the map (issue 26: 751 MB RSS for a 751 MB file) --------

namespace {

/// Resident KiB of this process's mapping that starts at `base` (/proc/self/smaps), -1 if there is none.
long residentKiB(const void* base) {
  std::ifstream in("/proc/self/smaps");
  char want[32];
  std::snprintf(want, sizeof want, "%lx-", reinterpret_cast<unsigned long>(base));
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    const std::string first = line.substr(0, line.find(' '));
    if (!first.empty() && first.find_first_not_of("0123456789abcdef-") == std::string::npos) {
      inside = line.rfind(want, 0) == 0;
    } else if (inside && line.rfind("Rss:", 0) == 0) {
      return std::stol(line.substr(4));
    }
  }
  return -1;
}

void writeFile(const fs::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

// open() checks every CRC by streaming the file through a 1 MiB buffer: a record longer than the buffer, and damage
// whose next record's sync marker lies across the buffer's edge (the scan's three cases), are found as fromBytes()
// finds them in place — the damaged record listed with its offset, the next whole record read, nothing else lost.
TEST(Reader, OpenChecksRecordsAcrossItsReadBufferAndResynchronisesAcrossItsEdge) {
  constexpr std::size_t kWindow = std::size_t{1} << 20;  // the reader's buffer
  const Session s = makeSession(2);
  const fs::path path = fs::temp_directory_path() / ("flrec-window-" + std::to_string(::getpid()) + ".flrec");
  OwnedFrame big;
  big.info.stream = "big";
  big.info.format = {fourcc::kMjpeg, 640, 480, {{0, 640 * 480 * 2}}};
  // Payload lengths putting the next record's marker 3, 2 and 1 bytes before the end of the scan's first window
  // (the scan starts a byte past the damaged record's offset), and around them.
  std::size_t headerBytes = 0;
  for (std::size_t len = kWindow - 20; len <= kWindow - 13; ++len) {
    SCOPED_TRACE("big payload " + std::to_string(len));
    big.planeBytes = {std::vector<std::uint8_t>(len - headerBytes, 0xab)};
    std::vector<std::uint8_t> bytes;
    {
      auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
      ASSERT_TRUE((*w)->writeMetadata(s.metadata).ok());
      ASSERT_TRUE((*w)->writeImu(s.imu[0]).ok());
      ASSERT_TRUE((*w)->writeFrame(big.info, big.planes()).ok());
      ASSERT_TRUE((*w)->writeFrame(s.frames[0].info, s.frames[0].planes()).ok());
      ASSERT_TRUE((*w)->writeGpio(s.gpio[0]).ok());
    }
    auto full = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
    ASSERT_TRUE(full.ok());
    const auto all = (*full)->records();
    if (headerBytes == 0) {  // the first pass measures the frame header, so that the next ones hit `len` exactly
      headerBytes = all[2].length - big.planeBytes[0].size();
      continue;
    }
    ASSERT_EQ(all[2].length, len);
    writeFile(path, bytes);
    auto whole = RecordingReader::open(path.string(), {.strict = true});
    ASSERT_TRUE(whole.ok()) << whole.error().message;
    ASSERT_EQ((*whole)->records().size(), all.size());
    for (const std::size_t at : {all[2].offset, all[2].payloadOffset() + len / 2}) {  // its sync marker, its payload
      auto damaged = bytes;
      damaged[at] ^= 0x5a;
      writeFile(path, damaged);
      auto strict = RecordingReader::open(path.string(), {.strict = true});
      ASSERT_FALSE(strict.ok());
      EXPECT_NE(strict.error().message.find("record #2 at byte offset " + std::to_string(all[2].offset)),
                std::string::npos)
          << strict.error().message;
      auto r = RecordingReader::open(path.string());
      ASSERT_TRUE(r.ok()) << r.error().message;
      ASSERT_EQ((*r)->problems().size(), 1u);
      EXPECT_EQ((*r)->problems()[0].offset, all[2].offset);
      EXPECT_NE((*r)->problems()[0].message.find("next whole record at byte offset " + std::to_string(all[3].offset)),
                std::string::npos)
          << (*r)->problems()[0].message;
      ASSERT_EQ((*r)->records().size(), all.size() - 1);
      EXPECT_EQ((*r)->records()[2].offset, all[3].offset);
      EXPECT_EQ((*r)->records()[3].offset, all[4].offset);
      EXPECT_FALSE((*r)->truncation());
      auto mem = RecordingReader::fromBytes(damaged, path.string());  // the same reading in place
      ASSERT_TRUE(mem.ok());
      ASSERT_EQ((*mem)->problems().size(), 1u);
      EXPECT_EQ((*mem)->problems()[0].message, (*r)->problems()[0].message);
    }
  }
  fs::remove(path);
}

// After open() no page of the mapping is resident; reading the payloads brings them in; releasePages() drops them and
// the bytes read again are the same.
TEST(Reader, OpenTouchesNoPageOfTheMapAndReleasePagesDropsThem) {
  const fs::path path = fs::temp_directory_path() / ("flrec-rss-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  OwnedFrame f = makeSyntheticFrame(rawFormat(fourcc::kYuyv, 640, 480), "front", 0, ms(0));
  {
    auto w = RecordingWriter::create(std::move(openFileSink(path.string()).value()));
    ASSERT_TRUE(w.ok());
    for (std::uint32_t i = 0; i < 12; ++i) {  // ~7 MiB
      f.info.sequence = i;
      f.info.stamp = ms(33 * i);
      ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
      ImuSample m;
      m.stamp = ms(33 * i + 1);
      ASSERT_TRUE((*w)->writeImu(m).ok());
    }
    ASSERT_TRUE((*w)->close().ok());
  }
  auto r = RecordingReader::open(path.string(), {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& recs = (*r)->records();
  ASSERT_EQ(recs.size(), 24u);
  const std::uint8_t* base = (*r)->payload(recs[0]).data() - recs[0].payloadOffset();  // no byte is read
  const long fileKiB = static_cast<long>((*r)->fileSize() / 1024);
  ASSERT_EQ(residentKiB(base), 0) << "open() touched the map";
  std::vector<std::uint32_t> crcs;
  for (const RecordRef& ref : recs) crcs.push_back(crc32((*r)->payload(ref)));
  EXPECT_GE(residentKiB(base), fileKiB * 9 / 10) << "reading the payloads brings their pages in";
  for (const RecordRef& ref : recs) (*r)->releasePages(ref);
  EXPECT_EQ(residentKiB(base), 0);
  for (std::size_t i = 0; i < recs.size(); ++i) EXPECT_EQ(crc32((*r)->payload(recs[i])), crcs[i]) << "record " << i;
  // One record's release drops its pages, rounded out to the 64 KiB fault-around blocks: the others stay.
  (*r)->releasePages(recs[4]);
  const long after = residentKiB(base);
  EXPECT_LE(after, fileKiB - static_cast<long>(recs[4].length / 1024) + 4);
  EXPECT_GE(after, fileKiB - static_cast<long>(recs[4].length / 1024) - 2 * 64 - 4);
  // Decoding frames and samples reads their fields by pread: the planes are views, still not read.
  for (const RecordRef& ref : recs) (*r)->releasePages(ref);
  for (const RecordRef& ref : recs) {
    if (ref.type == RecordType::Frame) {
      auto v = (*r)->frame(ref);
      ASSERT_TRUE(v.ok()) << v.error().message;
      EXPECT_EQ(v->planes[0].size(), f.planeBytes[0].size());
    } else {
      ASSERT_TRUE((*r)->imu(ref).ok());
    }
  }
  EXPECT_EQ((*r)->streams(), std::vector<std::string>{"front"});
  EXPECT_EQ(residentKiB(base), 0) << "decoding read the map";
  fs::remove(path);
}

// open() decodes through pread (fields) and the map (plane views); fromBytes() in place: the same answers, errors
// included, for every record — a frame whose name makes its fields longer than the first read (256 bytes), and one
// whose planes do not hold its rows, among them.
TEST(Reader, OpenDecodesEveryRecordAsFromBytesDoes) {
  Session s = makeSession(3);
  s.frames[4].info.stream = std::string(5000, 'n');
  OwnedFrame shortPlane = makeSyntheticFrame(rawFormat(fourcc::kYuyv, 32, 8), "front", 77, ms(500));
  shortPlane.planeBytes[0].resize(100);  // 8 rows of 64 bytes do not fit
  s.frames.push_back(std::move(shortPlane));
  auto bytes = writeSession(s, /*withEvents=*/true);
  const fs::path path = fs::temp_directory_path() / ("flrec-decode-" + std::to_string(::getpid()) + ".flrec");
  writeFile(path, bytes);
  auto file = RecordingReader::open(path.string(), {.strict = true});
  auto mem = RecordingReader::fromBytes(bytes, path.string(), {.strict = true});
  ASSERT_TRUE(file.ok() && mem.ok());
  ASSERT_EQ((*file)->records().size(), (*mem)->records().size());
  EXPECT_EQ((*file)->metadata(), (*mem)->metadata());
  EXPECT_EQ((*file)->streams(), (*mem)->streams());
  EXPECT_EQ((*file)->streams().size(), 4u);
  std::size_t failed = 0;
  auto same = [&](const auto& a, const auto& b, std::size_t i) {
    ASSERT_EQ(a.ok(), b.ok()) << "record " << i;
    if (!a.ok()) {
      EXPECT_EQ(a.error().message, b.error().message);
      ++failed;
    }
  };
  for (std::size_t i = 0; i < (*mem)->records().size(); ++i) {
    const RecordRef& r = (*mem)->records()[i];
    const auto ff = (*file)->frame(r);
    const auto fm = (*mem)->frame(r);
    same(ff, fm, i);
    if (ff.ok() && fm.ok()) {
      EXPECT_EQ(ff->info.stream, fm->info.stream);
      EXPECT_EQ(ff->info.stamp, fm->info.stamp);
      ASSERT_EQ(ff->planes.size(), fm->planes.size());
      for (std::size_t p = 0; p < ff->planes.size(); ++p) {
        EXPECT_EQ(ff->planes[p].data() - (*file)->payload(r).data(), fm->planes[p].data() - (*mem)->payload(r).data());
        EXPECT_TRUE(std::equal(ff->planes[p].begin(), ff->planes[p].end(), fm->planes[p].begin(), fm->planes[p].end()));
      }
    }
    same((*file)->imu(r), (*mem)->imu(r), i);
    same((*file)->gpio(r), (*mem)->gpio(r), i);
    same((*file)->event(r), (*mem)->event(r), i);
  }
  EXPECT_GT(failed, 3 * (*mem)->records().size()) << "each record fails as three of the four kinds, one frame as all";
  const auto bad = (*file)->frame((*file)->records()[(*file)->records().size() - 1]);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("plane 0 holds 100 bytes"), std::string::npos) << bad.error().message;
  fs::remove(path);
}

TEST(Recording, BadHeadersAreRefusedWithTheReason) {
  const auto good = writeSession(makeSession(1));
  auto expectError = [](std::vector<std::uint8_t> b, const std::string& needle) {
    auto r = RecordingReader::fromBytes(b, "hdr");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
  };
  expectError({}, "the file header needs 16");
  expectError(std::vector<std::uint8_t>(good.begin(), good.begin() + 10), "the file header needs 16");
  auto b = good;
  b[0] = 'X';
  expectError(b, "not a facelight recording");
  b = good;
  b[8] = 2;  // major 2, checksum now wrong too: the checksum is checked first
  expectError(b, "header checksum");
  // A consistent header of major version 2.
  ByteWriter h;
  h.bytes({reinterpret_cast<const std::uint8_t*>(kFileMagic), 8});
  h.u16(2);
  h.u16(0);
  h.u32(crc32(h.data()));
  expectError(h.data(), "version 2.0 is not supported");
}

TEST(Recording, MalformedPayloadsNameTheFieldAndOffset) {
  ByteWriter w;
  w.str16("front");
  w.u32(fourcc::kYuyv);
  w.u32(4);
  w.u32(2);
  auto f = decodeFrame(w.data(), 1000);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("stamp_ns"), std::string::npos) << f.error().message;
  EXPECT_NE(f.error().message.find("byte offset 1019"), std::string::npos) << f.error().message;
  // A YUYV plane holding fewer bytes than its rows need.
  OwnedFrame fr = makeSyntheticFrame(rawFormat(fourcc::kYuyv, 8, 4), "x", 1, ms(1));
  auto planes = fr.planes();
  planes[0].bytesUsed = 10;
  ByteWriter w2;
  encodeFrameHeader(fr.info, planes, w2);
  w2.bytes({fr.planeBytes[0].data(), 10});
  auto f2 = decodeFrame(w2.data(), 0);
  ASSERT_FALSE(f2.ok());
  EXPECT_NE(f2.error().message.find("holds 10 bytes"), std::string::npos) << f2.error().message;
  ByteWriter g;
  g.i64(5);
  g.u8(7);
  g.str16("x");
  auto ge = decodeGpio(g.data(), 0);
  ASSERT_FALSE(ge.ok());
  EXPECT_NE(ge.error().message.find("edge 7"), std::string::npos);
}

TEST(Recording, InjectedDiskFullIsARefusalAndTheFileStaysWhole) {
  const Session s = makeSession(4);
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes, 4000));
  ASSERT_TRUE(w.ok());
  std::size_t written = 0;
  Status last;
  for (const auto& f : s.frames) {
    last = (*w)->writeFrame(f.info, f.planes());
    if (!last) break;
    ++written;
  }
  ASSERT_FALSE(last.ok());
  EXPECT_EQ((*w)->state(), WriterState::DiskFull);
  EXPECT_NE(last.error().message.find("No space left"), std::string::npos) << last.error().message;
  EXPECT_FALSE((*w)->writeImu(s.imu[0]).ok());  // refuses further records, does not crash
  auto r = RecordingReader::fromBytes(bytes, "full", {.strict = true});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->records().size(), written);
  EXPECT_FALSE((*r)->truncation());
}

TEST(Recording, KernelDevFullRefusesCleanly) {
  if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "/dev/full not writable here";
  auto sink = openFileSink("/dev/full", /*overwrite=*/true);
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  auto w = RecordingWriter::create(std::move(sink.value()));
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("No space left on device"), std::string::npos) << w.error().message;
}

// ---- durability: the writer's fsync policy (issue 26: a recording was never fsync'd) ----------------------------

/// A wall clock the test moves by hand.
struct ManualClock {
  std::shared_ptr<Timestamp> t = std::make_shared<Timestamp>(ms(1000));
  std::function<Timestamp()> fn() const {
    return [t = t] { return *t; };
  }
  void advance(std::chrono::nanoseconds d) const { *t = Timestamp{t->sinceEpoch + d}; }
};

TEST(Writer, SyncsAfterASecondOfWallTimeOr64MiBWhicheverFirstAndAtClose) {
  const WriterLimits defaults;
  EXPECT_EQ(defaults.syncInterval, std::chrono::seconds(1));
  EXPECT_EQ(defaults.syncEveryBytes, std::uint64_t{64} << 20);

  // By time: an IMU sample every 100 ms of wall time; the 10th record is the first written a second after create.
  const Session s = makeSession(30);
  std::vector<std::uint8_t> bytes;
  auto sink = std::make_unique<MemorySink>(&bytes);
  MemorySink* mem = sink.get();
  const ManualClock clock;
  auto w = RecordingWriter::create(std::move(sink), {.clock = clock.fn()});
  ASSERT_TRUE(w.ok());
  EXPECT_EQ((*w)->durableBytes(), 0u);
  for (std::size_t i = 0; i < 30; ++i) {
    clock.advance(std::chrono::milliseconds(100));
    ASSERT_TRUE((*w)->writeImu(s.imu[i]).ok());
    const std::size_t written = i + 1;
    const std::size_t synced = written / 10 * 10;  // at records 10, 20, 30
    ASSERT_EQ((*w)->durableRecords(), synced) << "after record " << written;
    ASSERT_EQ((*w)->syncs(), synced / 10);
    if (written % 10 == 0) {
      EXPECT_EQ((*w)->durableBytes(), bytes.size());
    } else {
      EXPECT_LT((*w)->durableBytes(), bytes.size());
    }
  }
  EXPECT_EQ(mem->syncCalls, 3);

  // By size: an hour's interval, a 5000-byte bound; frames of ~2 KiB: a sync once 5000 bytes are unsynced.
  std::vector<std::uint8_t> bytes2;
  auto w2 = RecordingWriter::create(std::make_unique<MemorySink>(&bytes2),
                                    {.syncInterval = std::chrono::hours(1), .syncEveryBytes = 5000});
  ASSERT_TRUE(w2.ok());
  std::uint64_t durable = 0;
  for (const auto& f : s.frames) {
    const std::uint64_t before = bytes2.size();
    ASSERT_TRUE((*w2)->writeFrame(f.info, f.planes()).ok());
    if (bytes2.size() - durable >= 5000) {
      EXPECT_EQ((*w2)->durableBytes(), bytes2.size()) << "the bound is reached: synced";
      durable = bytes2.size();
    } else {
      EXPECT_EQ((*w2)->durableBytes(), durable) << "below the bound: not synced (" << before << ")";
    }
  }
  EXPECT_GT((*w2)->syncs(), 3u);
  // close(): the rest is synced, and further records are refused.
  ASSERT_TRUE((*w2)->writeImu(s.imu[0]).ok());
  EXPECT_LT((*w2)->durableBytes(), bytes2.size());
  ASSERT_TRUE((*w2)->close().ok());
  EXPECT_EQ((*w2)->durableBytes(), bytes2.size());
  EXPECT_EQ((*w2)->durableRecords(), (*w2)->recordsWritten());
  const Status after = (*w2)->writeImu(s.imu[1]);
  ASSERT_FALSE(after.ok());
  EXPECT_NE(after.error().message.find("closed"), std::string::npos) << after.error().message;
}

TEST(Writer, AFailingSyncIsReportedLikeAFailingWrite) {
  const Session s = makeSession(3);
  for (const int err : {EIO, ENOSPC}) {
    std::vector<std::uint8_t> bytes;
    auto sink = std::make_unique<MemorySink>(&bytes);
    MemorySink* mem = sink.get();
    auto w = RecordingWriter::create(std::move(sink), {.syncEveryBytes = 1});  // a sync after every record
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->writeMetadata(s.metadata).ok());
    const std::uint64_t durable = (*w)->durableBytes();
    ASSERT_EQ(durable, bytes.size());
    mem->failSyncWith = err;
    const Status st = (*w)->writeFrame(s.frames[0].info, s.frames[0].planes());
    ASSERT_FALSE(st.ok()) << "the write whose sync failed reports it";
    const std::string& msg = st.error().message;
    EXPECT_NE(msg.find("fdatasync"), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::strerror(err)), std::string::npos) << msg;
    EXPECT_NE(msg.find("durable up to byte " + std::to_string(durable)), std::string::npos) << msg;
    EXPECT_EQ((*w)->state(), err == ENOSPC ? WriterState::DiskFull : WriterState::Failed);
    EXPECT_EQ((*w)->stateMessage(), msg);
    EXPECT_EQ((*w)->durableBytes(), durable) << "what the failed sync covered is not durable";
    // Final: no further records, and no later sync pretends the file is durable (Linux may have dropped the pages).
    mem->failSyncWith = 0;
    EXPECT_FALSE((*w)->writeImu(s.imu[0]).ok());
    EXPECT_FALSE((*w)->sync().ok());
    EXPECT_FALSE((*w)->close().ok());
    EXPECT_EQ((*w)->durableBytes(), durable);
    // The bytes written are still a valid recording (the frame is in it; whether it survives a power cut is not known).
    auto r = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->records().size(), 2u);
  }
}

// What a power cut loses, measured by cutting the file: a file on disk written with the default policy (the wall clock
// injected: a record every 33 ms, as a 30 fps camera), cut at each durableBytes() the writer reported, reads back
// every record written before that sync, byte for byte; and the syncs came a second apart.
TEST(Writer, APowerCutAtTheLastSyncKeepsEveryRecordWrittenBeforeIt) {
  const Session s = makeSession(40);  // 120 frames, 40 IMU samples, 40 GPIO events: ~5.3 s at 33 ms a record
  const fs::path path = fs::temp_directory_path() / ("flrec-durable-" + std::to_string(::getpid()) + ".flrec");
  fs::remove(path);
  struct SyncPoint {
    std::uint64_t bytes, records;
    Timestamp at;
  };
  std::vector<SyncPoint> points;
  const ManualClock clock;
  {
    auto sink = openFileSink(path.string());
    ASSERT_TRUE(sink.ok()) << sink.error().message;
    auto w = RecordingWriter::create(std::move(sink.value()), {.clock = clock.fn()});
    ASSERT_TRUE(w.ok());
    auto note = [&] {
      if (points.empty() || (*w)->durableBytes() != points.back().bytes)
        points.push_back({(*w)->durableBytes(), (*w)->durableRecords(), *clock.t});
      ASSERT_LE((*w)->durableBytes(), fs::file_size(path));
    };
    ASSERT_TRUE((*w)->writeMetadata(s.metadata).ok());
    for (std::size_t i = 0; i < s.frames.size(); ++i) {
      clock.advance(std::chrono::milliseconds(33));
      ASSERT_TRUE((*w)->writeFrame(s.frames[i].info, s.frames[i].planes()).ok());
      note();
      if (i % 3 == 2) {
        ASSERT_TRUE((*w)->writeImu(s.imu[i / 3]).ok());
        ASSERT_TRUE((*w)->writeGpio(s.gpio[i / 3]).ok());
        note();
      }
    }
    ASSERT_TRUE((*w)->writeEvent({"front", {SourceEventKind::Stall, ms(4000), 1, "stalled"}}).ok());
    ASSERT_GE(points.size(), 4u);  // the start (nothing durable) and a sync at ~1, 2 and 3 s
    // The interval: consecutive syncs a second of wall time apart (the first a second after create), never more
    // than one record's step late.
    Timestamp prev = ms(1000);
    for (const SyncPoint& p : points) {
      if (p.bytes == 0) continue;
      const auto gap = checked::diffSat(p.at, prev);
      EXPECT_GE(gap, std::chrono::seconds(1));
      EXPECT_LT(gap, std::chrono::seconds(1) + std::chrono::milliseconds(33));
      prev = p.at;
    }
    ASSERT_TRUE((*w)->close().ok());
    EXPECT_EQ((*w)->durableBytes(), fs::file_size(path));
  }
  std::vector<std::uint8_t> file(fs::file_size(path));
  {
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(file.data()), static_cast<std::streamsize>(file.size()));
  }
  auto full = RecordingReader::fromBytes(file, "full", {.strict = true});
  ASSERT_TRUE(full.ok());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const SyncPoint& p = points[k];
    if (p.bytes == 0) continue;
    // The power cut right after this sync: the file is its durable prefix.
    auto r = RecordingReader::fromBytes(std::span(file).first(p.bytes), "cut", {.strict = true});
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FALSE((*r)->truncation()) << "a sync ends on a record boundary";
    ASSERT_EQ((*r)->records().size(), p.records);
    for (std::size_t i = 0; i < p.records; ++i) {
      const auto a = (*r)->payload((*r)->records()[i]);
      const auto b = (*full)->payload((*full)->records()[i]);
      ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "record " << i;
    }
    // The worst power cut before the next sync (all but its last byte on disk) loses at most the interval's records.
    const std::uint64_t next = k + 1 < points.size() ? points[k + 1].bytes : file.size();
    auto worst = RecordingReader::fromBytes(std::span(file).first(next - 1), "cut", {.strict = true});
    ASSERT_TRUE(worst.ok());
    EXPECT_GE((*worst)->records().size(), p.records);
  }
  // And one through the file system: a copy of the file cut at the second sync, opened from disk and replayed.
  const fs::path cut = path.string() + ".cut";
  fs::copy_file(path, cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, points[2].bytes);
  auto r = RecordingReader::open(cut.string(), {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ((*r)->records().size(), points[2].records);
  auto src = ReplayFrameSource::create(*r, {.stream = "front"});
  ASSERT_TRUE(src.ok());
  std::size_t front = 0;
  for (const std::size_t i : (*r)->recordsOfType(RecordType::Frame))
    front += (*r)->frame((*r)->records()[i])->info.stream == "front";
  EXPECT_GT(front, 0u);
  EXPECT_EQ((*src)->frameCount(), front);
  fs::remove(cut);
  fs::remove(path);
}

// A FIFO as the recording: open() without O_NONBLOCK waited for a writer for ever (facelightd --replay hung in it,
// beyond SIGTERM). It is refused at once, as is anything else that is not a regular file (issue 26).
TEST(Recording, OpeningAFifoADeviceOrADirectoryIsRefusedAtOnce) {
  const fs::path dir = fs::temp_directory_path() / ("recording-fifo-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path fifo = dir / "run.flrec";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  auto opened = std::async(std::launch::async, [&] { return RecordingReader::open(fifo.string()); });
  if (opened.wait_for(std::chrono::seconds(2)) != std::future_status::ready) {
    ADD_FAILURE() << "RecordingReader::open blocked on a FIFO";
    const int w = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // a writer comes and goes: the open returns
    if (w >= 0) ::close(w);
  }
  auto r = opened.get();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(fifo.string() + ": not a regular file: a FIFO"), std::string::npos)
      << r.error().message;
  r = RecordingReader::open(dir.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not a regular file: a directory"), std::string::npos) << r.error().message;
  r = RecordingReader::open("/dev/null");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not a regular file: a device"), std::string::npos) << r.error().message;
  fs::remove_all(dir);
}

TEST(Recording, SizeAndDurationLimitsStopAtAWholeRecord) {
  const Session s = makeSession(8);
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes), {.maxBytes = 6000});
  ASSERT_TRUE(w.ok());
  for (const auto& f : s.frames)
    if (!(*w)->writeFrame(f.info, f.planes())) break;
  EXPECT_EQ((*w)->state(), WriterState::LimitReached);
  EXPECT_LE(bytes.size(), 6000u);
  auto r = RecordingReader::fromBytes(bytes, "lim", {.strict = true});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->records().size(), (*w)->recordsWritten());

  std::vector<std::uint8_t> b2;
  auto w2 = RecordingWriter::create(std::make_unique<MemorySink>(&b2), {.maxDuration = std::chrono::milliseconds(100)});
  ASSERT_TRUE(w2.ok());
  std::size_t n = 0;
  for (const auto& f : s.frames) {
    if (!(*w2)->writeFrame(f.info, f.planes())) break;
    ++n;
  }
  EXPECT_EQ((*w2)->state(), WriterState::LimitReached);
  EXPECT_NE((*w2)->stateMessage().find("duration limit"), std::string::npos);
  // Frames at 0,5,7,33,38,40,66,71,73,99 ms are within 100 ms; the one at 104 ms is not.
  EXPECT_EQ(n, 10u);
}

TEST(Replay, FramesComeBackBitExactWithSeek) {
  const Session s = makeSession(5);
  const auto bytes = writeSession(s);
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  auto src = ReplayFrameSource::create(*r, {.stream = "back"});
  ASSERT_TRUE(src.ok()) << src.error().message;
  ASSERT_TRUE((*src)->start().ok());
  std::vector<const OwnedFrame*> back;
  for (const auto& f : s.frames)
    if (f.info.stream == "back") back.push_back(&f);
  ASSERT_EQ((*src)->frameCount(), back.size());
  for (const OwnedFrame* want : back) {
    NextFrame nf = (*src)->next(std::chrono::milliseconds(100));
    ASSERT_EQ(nf.status, NextStatus::Frame);
    std::vector<std::span<const std::uint8_t>> planes;
    for (const auto& p : nf.frame.planes()) planes.emplace_back(p.data, p.bytesUsed);
    expectSameFrame(*want, nf.frame.info(), planes);
  }
  EXPECT_EQ((*src)->next(std::chrono::milliseconds(1)).status, NextStatus::EndOfStream);
  ASSERT_TRUE((*src)->seek(back[2]->info.stamp).ok());
  NextFrame nf = (*src)->next(std::chrono::milliseconds(100));
  ASSERT_EQ(nf.status, NextStatus::Frame);
  EXPECT_EQ(nf.frame.sequence(), back[2]->info.sequence);
  EXPECT_FALSE((*src)->seekToFrame(99).ok());
  EXPECT_EQ((*src)->stats().frames, back.size() + 1);
  EXPECT_FALSE((*src)->setControls({}).ok());
}

TEST(Replay, ThePoolIsTheBackPressure) {
  const auto bytes = writeSession(makeSession(6));
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  auto src = ReplayFrameSource::create(*r, {.stream = "front", .poolSize = 2});
  ASSERT_TRUE(src.ok());
  ASSERT_TRUE((*src)->start().ok());
  NextFrame a = (*src)->next(std::chrono::milliseconds(10));
  NextFrame b = (*src)->next(std::chrono::milliseconds(10));
  ASSERT_EQ(a.status, NextStatus::Frame);
  ASSERT_EQ(b.status, NextStatus::Frame);
  Frame copy = a.frame;  // a copy shares the slot
  EXPECT_EQ((*src)->next(std::chrono::milliseconds(10)).status, NextStatus::Timeout);
  EXPECT_EQ((*src)->stats().poolExhausted, 1u);
  a.frame.reset();
  EXPECT_EQ((*src)->next(std::chrono::milliseconds(10)).status, NextStatus::Timeout);  // copy still holds it
  copy.reset();
  NextFrame c = (*src)->next(std::chrono::milliseconds(10));
  ASSERT_EQ(c.status, NextStatus::Frame);
  EXPECT_EQ(c.frame.sequence(), 2u);  // nothing skipped while waiting
}

TEST(Replay, SequenceGapsAndReorderedStampsAreCounted) {
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
  ASSERT_TRUE(w.ok());
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 8, 4);
  const std::uint32_t seqs[] = {0, 1, 4, 5, 6, 10};
  const std::int64_t stamps[] = {0, 33, 133, 120, 200, 333};  // 120 < 133: reordered
  for (int i = 0; i < 6; ++i) {
    auto f = makeSyntheticFrame(fmt, "front", seqs[i], ms(stamps[i]));
    ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
  }
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  auto src = ReplayFrameSource::create(*r);
  ASSERT_TRUE(src.ok());
  ASSERT_TRUE((*src)->start().ok());
  while ((*src)->next(std::chrono::milliseconds(10)).status == NextStatus::Frame) {
  }
  const FrameSourceStats st = (*src)->stats();
  EXPECT_EQ(st.frames, 6u);
  EXPECT_EQ(st.dropped, 2u + 3u);
  EXPECT_EQ(st.reordered, 1u);
}

TEST(Replay, RecordedPaceSpacesFramesByTheirStamps) {
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
  ASSERT_TRUE(w.ok());
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 8, 4);
  for (std::uint32_t i = 0; i < 5; ++i) {
    auto f = makeSyntheticFrame(fmt, "front", i, ms(20 * i));
    ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
  }
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  auto src = ReplayFrameSource::create(*r, {.stream = "", .pace = ReplayPace::Recorded, .speed = 2.0});
  ASSERT_TRUE(src.ok());
  ASSERT_TRUE((*src)->start().ok());
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) ASSERT_EQ((*src)->next(std::chrono::seconds(1)).status, NextStatus::Frame);
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(took, std::chrono::milliseconds(40));  // 80 ms of stamps at 2x speed; never early
  // A timeout shorter than the wait returns Timeout and keeps the frame.
  ASSERT_TRUE((*src)->seekToFrame(0).ok());
  ASSERT_EQ((*src)->next(std::chrono::seconds(1)).status, NextStatus::Frame);
  EXPECT_EQ((*src)->next(std::chrono::milliseconds(1)).status, NextStatus::Timeout);
  EXPECT_EQ((*src)->position(), 1u);
}

TEST(Replay, ASharedEpochKeepsTheStreamsRecordedOffset) {
  // Two paced clocks of one recording: the first record asked for (frames at 100 s) anchors both; an IMU sample
  // stamped 0.3 s later is due 0.3 s after it, one stamped before the anchor at once. Alone, the IMU clock would
  // start at its own first sample and run 0.3 s early.
  auto epoch = std::make_shared<ReplayEpoch>();
  ReplayClock frames(ReplayPace::Recorded, 1.0, epoch), imu(ReplayPace::Recorded, 1.0, epoch);
  EXPECT_EQ(frames.untilDue(ms(100'000)), Duration{0});
  const Duration wait = imu.untilDue(ms(100'300));
  EXPECT_LE(wait, std::chrono::milliseconds(300));
  EXPECT_GT(wait, std::chrono::milliseconds(200));
  EXPECT_EQ(imu.untilDue(ms(99'900)), Duration{0});
  ReplayClock alone(ReplayPace::Recorded, 1.0);
  EXPECT_EQ(alone.untilDue(ms(100'300)), Duration{0});
  // A seek restarts the shared origin: the next record asked for anchors again.
  imu.restart();
  EXPECT_EQ(imu.untilDue(ms(500'000)), Duration{0});
  const Duration later = frames.untilDue(ms(500'100));
  EXPECT_GT(later, std::chrono::milliseconds(0));
}

TEST(Replay, ImuAndGpioSamplesReplayInOrderWithSeek) {
  const Session s = makeSession(5);
  const auto bytes = writeSession(s);
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  ImuReplay imu(*r);
  ASSERT_EQ(imu.size(), s.imu.size());
  for (const ImuSample& want : s.imu) {
    auto got = imu.next(std::chrono::milliseconds(0));
    ASSERT_TRUE(got);
    EXPECT_EQ(got->stamp, want.stamp);
    EXPECT_EQ(got->accel_mps2, want.accel_mps2);
  }
  EXPECT_FALSE(imu.next(std::chrono::milliseconds(0)));
  imu.seek(s.imu[3].stamp);
  EXPECT_EQ(imu.next(std::chrono::milliseconds(0))->stamp, s.imu[3].stamp);
  GpioReplay gpio(*r);
  ASSERT_EQ(gpio.size(), s.gpio.size());
  EXPECT_EQ(gpio.next(std::chrono::milliseconds(0))->line, "calibrate");
  EXPECT_EQ(gpio.next(std::chrono::milliseconds(0))->edge, GpioEdge::Falling);
}

TEST(Replay, ImuReplayImplementsImuSourceAndRejectsReorderedSamples) {
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
  ASSERT_TRUE(w.ok());
  for (std::int64_t t : {0, 10, 20, 15, 30}) {
    ImuSample s;
    s.stamp = ms(t);
    s.hasGyro = true;
    s.gyro_radps = {0.01 * static_cast<double>(t), 0, 0};
    ASSERT_TRUE((*w)->writeImu(s).ok());
  }
  auto r = RecordingReader::fromBytes(bytes, "imu");
  ASSERT_TRUE(r.ok());
  ImuReplaySource src(*r);
  ImuSource& imu = src;  // through the interface the IMU thread uses
  std::vector<ImuReadStatus> st;
  std::vector<std::int64_t> stamps;
  for (int i = 0; i < 6; ++i) {
    ImuRead rd = imu.next(std::chrono::milliseconds(0));
    st.push_back(rd.status);
    if (rd.status == ImuReadStatus::Sample) stamps.push_back(rd.sample.stamp.sinceEpoch.count() / 1'000'000);
    if (rd.status == ImuReadStatus::Fault) {
      EXPECT_NE(rd.error.message.find("before its predecessor"), std::string::npos);
    }
  }
  EXPECT_EQ(stamps, (std::vector<std::int64_t>{0, 10, 20, 30}));
  EXPECT_EQ(st[3], ImuReadStatus::Fault);
  EXPECT_EQ(st[5], ImuReadStatus::EndOfStream);
  EXPECT_NE(imu.describe().find("5 IMU samples"), std::string::npos) << imu.describe();
}

// ---- stamps from a crafted file (issue 26, break 1) ----------------------------------------------------------

namespace {
constexpr std::int64_t kLowest = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kHighest = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kEdge = (std::int64_t{1} << 62) - 1;  ///< the largest stamp the format allows (±)

Timestamp ns(std::int64_t v) { return Timestamp{Duration{v}}; }

/// A recording (CRC valid: the project's writer) of GREY frames with these stamps, sequence 0, 1, ...
std::vector<std::uint8_t> framesStamped(std::initializer_list<std::int64_t> stamps) {
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes));
  EXPECT_TRUE(w.ok());
  std::uint32_t seq = 0;
  for (std::int64_t t : stamps) {
    auto f = makeSyntheticFrame(rawFormat(fourcc::kGrey, 8, 4), "front", seq++, ns(t));
    EXPECT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
  }
  return bytes;
}
}  // namespace

TEST(Recording, AStampOutsideTheFormatsRangeIsRefusedAtDecodeNamingIt) {
  // CRC-valid records (the fuzzer's random mutations never get this far) whose stamps no CLOCK_MONOTONIC gives.
  const auto bytes = framesStamped({0, kLowest, kEdge, -kEdge, kHighest, kEdge + 1});
  std::vector<std::uint8_t> more;
  {
    auto w = RecordingWriter::create(std::make_unique<MemorySink>(&more));
    ASSERT_TRUE(w.ok());
    ImuSample s;
    s.stamp = ns(kLowest);
    ASSERT_TRUE((*w)->writeImu(s).ok());
    ASSERT_TRUE((*w)->writeGpio({ns(kHighest), "snapshot", GpioEdge::Rising}).ok());
    ASSERT_TRUE((*w)->writeEvent({"front", {SourceEventKind::Stall, ns(kLowest), 1, "x"}}).ok());
  }
  auto r = RecordingReader::fromBytes(bytes, "mem", {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;  // every checksum is right
  ASSERT_EQ((*r)->records().size(), 6u);
  const bool decodes[] = {true, false, true, true, false, false};
  for (std::size_t i = 0; i < 6; ++i) {
    auto f = (*r)->frame((*r)->records()[i]);
    EXPECT_EQ(f.ok(), decodes[i]) << "record " << i;
    if (!f.ok()) {
      EXPECT_NE(f.error().message.find("stamp_ns"), std::string::npos) << f.error().message;
      EXPECT_NE(f.error().message.find("record #" + std::to_string(i)), std::string::npos) << f.error().message;
    }
  }
  auto m = RecordingReader::fromBytes(more, "mem");
  ASSERT_TRUE(m.ok());
  ASSERT_EQ((*m)->records().size(), 3u);
  EXPECT_FALSE((*m)->imu((*m)->records()[0]).ok());
  EXPECT_FALSE((*m)->gpio((*m)->records()[1]).ok());
  EXPECT_FALSE((*m)->event((*m)->records()[2]).ok());
}

TEST(Replay, CraftedStampsAreRefusedOrPlayWithoutOverflow) {
  // INT64_MIN after a frame at kEdge: the sequence tracker's "stamped N ns before its predecessor" was a signed
  // overflow (the daemon's SIGSEGV). Now that frame does not decode and its neighbours play; −kEdge after kEdge,
  // 2^63 − 2 ns back, plays too, paced or not, without overflow in the tracker or in the pacing (due at once: its
  // stamp is long before the first frame's).
  const auto bytes = framesStamped({kEdge, kLowest, -kEdge, 2'000'000'000});
  auto r = RecordingReader::fromBytes(bytes, "mem");
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE((*r)->frame((*r)->records()[1]).ok());
  for (ReplayPace pace : {ReplayPace::AsFastAsPossible, ReplayPace::Recorded}) {
    auto src = ReplayFrameSource::create(*r, {.stream = "", .pace = pace, .speed = 1.0});
    ASSERT_TRUE(src.ok()) << src.error().message;
    ASSERT_TRUE((*src)->start().ok());
    std::vector<std::int64_t> played;
    for (int i = 0; i < 3; ++i) {
      NextFrame n = (*src)->next(std::chrono::milliseconds(50));
      ASSERT_EQ(n.status, NextStatus::Frame) << i;
      played.push_back(n.frame.info().stamp.sinceEpoch.count());
    }
    EXPECT_EQ(played, (std::vector<std::int64_t>{kEdge, -kEdge, 2'000'000'000}));
    EXPECT_EQ((*src)->next(std::chrono::milliseconds(10)).status, NextStatus::EndOfStream);
    EXPECT_EQ((*src)->stats().reordered, 1u);  // −kEdge after kEdge
  }
  // A speed whose waits no clock can hold is refused when the source is made, NaN too.
  for (double speed : {1e-300, 1e300, std::nan("")})
    EXPECT_FALSE(ReplayFrameSource::create(*r, {.stream = "", .pace = ReplayPace::Recorded, .speed = speed}).ok());
}

TEST(Replay, TheSequenceTrackerTakesAnyStampsALiveDeviceGives) {
  // A live device's stamps are not checked by a decoder: the tracker's own difference must not overflow.
  EventLog log;
  SequenceTracker t;
  EXPECT_EQ(t.observe(0, ns(kHighest), "dev", log), 0u);
  EXPECT_EQ(t.observe(1, ns(kLowest), "dev", log), 0u);
  EXPECT_EQ(t.observe(2, ns(kHighest), "dev", log), 0u);
  const auto events = log.take();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, SourceEventKind::TimestampReordered);
  EXPECT_NE(events[0].detail.find(std::to_string(kHighest) + " ns before"), std::string::npos) << events[0].detail;
}

TEST(Recording, TheDurationLimitTakesStampsFarApart) {
  // maxDuration compares a stamp's distance from the first: INT64_MIN first, INT64_MAX next would overflow.
  std::vector<std::uint8_t> bytes;
  auto w = RecordingWriter::create(std::make_unique<MemorySink>(&bytes), {.maxDuration = std::chrono::seconds(1)});
  ASSERT_TRUE(w.ok());
  auto a = makeSyntheticFrame(rawFormat(fourcc::kGrey, 8, 4), "front", 0, ns(kLowest));
  auto b = makeSyntheticFrame(rawFormat(fourcc::kGrey, 8, 4), "front", 1, ns(kHighest));
  ASSERT_TRUE((*w)->writeFrame(a.info, a.planes()).ok());
  EXPECT_FALSE((*w)->writeFrame(b.info, b.planes()).ok()) << "far past the limit";
  EXPECT_EQ((*w)->state(), WriterState::LimitReached);
}

namespace {
/// `bytes` with one more record, of `type` and `flags`, whose checksum is right.
std::vector<std::uint8_t> withRecord(std::vector<std::uint8_t> bytes, std::uint16_t type, std::uint16_t flags) {
  const std::vector<std::uint8_t> payload = {1, 2, 3};
  ByteWriter h;
  h.u32(kRecordSync);
  h.u16(type);
  h.u16(flags);
  h.u32(static_cast<std::uint32_t>(payload.size()));
  std::uint32_t c = crc32({h.data().data() + 4, 8});
  c = crc32(payload, c);
  h.u32(c);
  h.bytes(payload);
  bytes.insert(bytes.end(), h.data().begin(), h.data().end());
  return bytes;
}
/// `bytes` with the header's minor version set (and its checksum made right again).
std::vector<std::uint8_t> withMinor(std::vector<std::uint8_t> bytes, std::uint16_t minor) {
  bytes[10] = static_cast<std::uint8_t>(minor);
  bytes[11] = static_cast<std::uint8_t>(minor >> 8);
  const std::uint32_t c = crc32({bytes.data(), 12});
  for (int i = 0; i < 4; ++i) bytes[12 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(c >> (8 * i));
  return bytes;
}
}  // namespace

TEST(Recording, ANewerMinorIsReadAndSaysSoAndUnknownRecordsInAnOlderOneAreProblems) {
  // The versioning rule (docs/recording-format.md): a newer minor is read, by this reader's rules, and the reader
  // says so and what it left out; in a file of this reader's own version an unknown type or flag is not the format's.
  const auto base = writeSession(makeSession(2));
  const auto extra = withRecord(withRecord(base, 9, 0), static_cast<std::uint16_t>(RecordType::Imu), 4);
  auto old = RecordingReader::fromBytes(extra, "v1.0");
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_FALSE((*old)->versionNote());
  ASSERT_EQ((*old)->problems().size(), 2u);
  EXPECT_NE((*old)->problems()[0].message.find("type 9 is not a version 1.0 record type"), std::string::npos)
      << (*old)->problems()[0].message;
  EXPECT_NE((*old)->problems()[1].message.find("flags 4"), std::string::npos) << (*old)->problems()[1].message;
  EXPECT_EQ((*old)->records().size(), RecordingReader::fromBytes(base, "base").value()->records().size());
  EXPECT_FALSE(RecordingReader::fromBytes(extra, "v1.0", {.strict = true}).ok());

  const auto v17 = withMinor(extra, 7);
  auto newer = RecordingReader::fromBytes(v17, "v1.7", {.strict = true});
  ASSERT_TRUE(newer.ok()) << newer.error().message;
  EXPECT_EQ((*newer)->versionMinor(), 7);
  EXPECT_TRUE((*newer)->problems().empty());
  ASSERT_TRUE((*newer)->versionNote());
  EXPECT_NE((*newer)->versionNote()->find("recording format 1.7 is newer than this reader's 1.0"), std::string::npos)
      << *(*newer)->versionNote();
  EXPECT_NE((*newer)->versionNote()->find("1 records of types 1.0 does not know skipped, 1 records with flags"),
            std::string::npos)
      << *(*newer)->versionNote();
  EXPECT_EQ(withMinor(base, 0), base) << "the helper rewrites the header the writer wrote";
}
