// A looped replay whose time runs on (ReplayOptions::lapShift, SampleReplay::loopWithShift): what `facelightd
// --replay-loop` soaks on. Oracle: lap k of a frame or sample is the recorded one stamped k * lapPeriod later, every
// stream keeps its recorded offset to the others, and the sequence numbers follow on without a gap or a reorder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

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

Timestamp ms(std::int64_t v) { return Timestamp{std::chrono::milliseconds(v)}; }

/// 5 front frames 1000..1132 ms (33 ms apart, sequence 7..11), 5 back frames 5 ms after each, IMU samples from
/// 990 ms every 10 ms to 1140 ms.
std::shared_ptr<const RecordingReader> loopRecording(const fs::path& path) {
  auto sink = openFileSink(path.string(), true);
  EXPECT_TRUE(sink.ok());
  auto w = RecordingWriter::create(std::move(*sink));
  EXPECT_TRUE(w.ok());
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 8, 4);
  for (std::int64_t t = 990; t <= 1140; t += 10) {
    ImuSample s;
    s.stamp = ms(t);
    s.hasGyro = true;
    s.gyro_radps = {0.0, 0.0, static_cast<double>(t)};
    EXPECT_TRUE((*w)->writeImu(s).ok());
  }
  for (std::uint32_t i = 0; i < 5; ++i) {
    auto f = makeSyntheticFrame(fmt, "front", 7 + i, ms(1000 + 33 * i));
    EXPECT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
    auto b = makeSyntheticFrame(fmt, "back", 100 + i, ms(1005 + 33 * i));
    EXPECT_TRUE((*w)->writeFrame(b.info, b.planes()).ok());
  }
  w->reset();
  auto r = RecordingReader::open(path.string());
  EXPECT_TRUE(r.ok()) << r.error().message;
  return *r;
}

class ReplayLoop : public ::testing::Test {
 protected:
  fs::path path_ = fs::temp_directory_path() / ("facelight_loop_" + std::to_string(::getpid()) + ".flrec");
  void TearDown() override { fs::remove(path_); }
};

}  // namespace

TEST_F(ReplayLoop, TheLapPeriodSpansEveryStreamPlusOneFrameInterval) {
  auto r = loopRecording(path_);
  // From the first IMU sample (990 ms) to the last (1140 ms), plus the front stream's 33 ms.
  EXPECT_EQ(lapPeriod(*r), std::chrono::milliseconds(150 + 33));
}

TEST_F(ReplayLoop, EachLapIsTheRecordingShiftedByTheLapWithSequenceNumbersFollowingOn) {
  auto r = loopRecording(path_);
  const Duration lap = lapPeriod(*r);
  ReplayOptions o;
  o.stream = "front";
  o.loop = true;
  o.lapShift = lap;
  auto src = ReplayFrameSource::create(r, o);
  ASSERT_TRUE(src.ok()) << src.error().message;
  ASSERT_TRUE((*src)->start().ok());
  for (int k = 0; k < 4; ++k)
    for (std::uint32_t i = 0; i < 5; ++i) {
      NextFrame n = (*src)->next(std::chrono::milliseconds(100));
      ASSERT_EQ(n.status, NextStatus::Frame);
      EXPECT_EQ(n.frame.stamp(), ms(1000 + 33 * i) + k * lap) << "lap " << k << " frame " << i;
      EXPECT_EQ(n.frame.info().sequence, 7 + i + 5u * static_cast<std::uint32_t>(k));
    }
  EXPECT_EQ((*src)->laps(), 3u);
  // Time ran on: no reorder, no sequence gap, no end.
  const FrameSourceStats st = (*src)->stats();
  EXPECT_EQ(st.reordered, 0u);
  EXPECT_EQ(st.dropped, 0u);

  ImuReplaySource imu(r);
  imu.loopWithShift(lap);
  Timestamp last{};
  for (int k = 0; k < 3; ++k)
    for (std::int64_t t = 990; t <= 1140; t += 10) {
      ImuRead s = imu.next(std::chrono::milliseconds(0));
      ASSERT_EQ(s.status, ImuReadStatus::Sample) << s.error.message;
      EXPECT_EQ(s.sample.stamp, ms(t) + k * lap);
      EXPECT_EQ(s.sample.gyro_radps.z(), static_cast<double>(t));
      EXPECT_GT(s.sample.stamp, last);
      last = s.sample.stamp;
    }
}

TEST_F(ReplayLoop, WithoutAShiftALapReplaysTheRecordedStampsAndANegativeShiftIsRefused) {
  auto r = loopRecording(path_);
  ReplayOptions o;
  o.stream = "back";
  o.loop = true;
  auto src = ReplayFrameSource::create(r, o);
  ASSERT_TRUE(src.ok());
  ASSERT_TRUE((*src)->start().ok());
  for (int i = 0; i < 6; ++i) ASSERT_EQ((*src)->next(std::chrono::milliseconds(100)).status, NextStatus::Frame);
  EXPECT_EQ((*src)->laps(), 1u);
  o.lapShift = -std::chrono::milliseconds(1);
  auto bad = ReplayFrameSource::create(r, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("negative lap shift"), std::string::npos) << bad.error().message;
  // The IMU replay without a shift ends.
  ImuReplaySource imu(r);
  for (int i = 0; i < 16; ++i) ASSERT_EQ(imu.next(std::chrono::milliseconds(0)).status, ImuReadStatus::Sample);
  EXPECT_EQ(imu.next(std::chrono::milliseconds(0)).status, ImuReadStatus::EndOfStream);
}
