#pragma once
// Replay sources: a recording drives the same interfaces as live hardware. Frames are handed out zero-copy (they
// point into the mapped file) through a bounded pool, so back-pressure behaves as with a V4L2 buffer pool; stamps,
// sequence numbers, formats, strides and controls are the recorded ones, bit for bit.
//
// Threads: one thread drives a source (next, seek); frames may be released on any thread.
#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/sync.hpp"
#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/recording/reader.hpp"

namespace facelight::drivers::recording {

/// The speeds a replay source accepts: beyond them a wait is years or nothing (1e-300 overflowed the time conversion).
inline constexpr double kMinReplaySpeed = 1e-6, kMaxReplaySpeed = 1e6;

enum class ReplayPace : std::uint8_t {
  AsFastAsPossible,  ///< no waiting between records
  Recorded,          ///< records come out spaced as their stamps were (divided by `speed`)
};

/// One wall-clock origin for the paced sources of one recording (its frame streams, its IMU samples), so they keep
/// their recorded timing against each other: the first record any of them asks for anchors them all (a record
/// stamped before the anchor is due at once). Without it each source starts its own clock at its own first record,
/// and an IMU stream that began half a second before the frames would run half a second late. Thread-safe.
class ReplayEpoch {
 public:
  /// The (record stamp, wall time) origin: set from these values by the first caller, returned to every caller.
  [[nodiscard]] std::pair<Timestamp, Timestamp> anchor(Timestamp stamp, Timestamp wallNow);
  /// The origin once a source has anchored it (nothing before): what a consumer needs to tell when a stamped record
  /// was due on the wall clock (a paced replay's latency).
  [[nodiscard]] std::optional<std::pair<Timestamp, Timestamp>> origin() const;
  void reset();

 private:
  mutable Mutex mutex_;
  std::optional<std::pair<Timestamp, Timestamp>> origin_ FL_GUARDED_BY(mutex_);
};

/// Maps sensor stamps to wall (CLOCK_MONOTONIC) deadlines for paced replay. Restarts at every seek (a shared epoch
/// is then re-anchored by whichever source asks next).
class ReplayClock {
 public:
  ReplayClock(ReplayPace pace, double speed, std::shared_ptr<ReplayEpoch> epoch = nullptr)
      : pace_(pace), speed_(speed > 0 ? speed : 1.0), epoch_(std::move(epoch)) {}
  void restart() {
    started_ = false;
    if (epoch_) epoch_->reset();
  }
  /// How long to wait before a record stamped `stamp` is due (zero if due now or unpaced).
  [[nodiscard]] Duration untilDue(Timestamp stamp);

 private:
  ReplayPace pace_;
  double speed_;
  std::shared_ptr<ReplayEpoch> epoch_;
  bool started_ = false;
  Timestamp firstStamp_;
  Timestamp wallStart_;
};

struct ReplayOptions {
  std::string stream;  ///< which frame stream ("front"); empty = the first in the file
  ReplayPace pace = ReplayPace::AsFastAsPossible;
  double speed = 1.0;  ///< for Recorded pace: kMinReplaySpeed..kMaxReplaySpeed
  bool loop = false;   ///< start again after the last frame (sequence/stamps then restart: a reorder event)
  /// With `loop`: when positive, each lap's stamps are this much later than the last lap's and its sequence numbers
  /// follow on, so time runs on across laps (a replay that never ends, for soaks; lapPeriod gives the value that
  /// keeps a recording's streams together). Zero: every lap replays the recorded stamps again.
  Duration lapShift{0};
  std::size_t poolSize = 4;                      ///< frames that may be held at once (like REQBUFS count)
  std::shared_ptr<ReplayEpoch> epoch = nullptr;  ///< shared with the recording's other paced sources (see ReplayEpoch)
};

/// A FrameSource over one stream of a recording.
class ReplayFrameSource final : public FrameSource {
 public:
  [[nodiscard]] static Result<std::unique_ptr<ReplayFrameSource>> create(std::shared_ptr<const RecordingReader> reader,
                                                                         ReplayOptions options = {});

  Status start() override;
  void stop() override { started_ = false; }
  NextFrame next(std::chrono::milliseconds timeout) override;
  Status setControls(const ControlSettings& settings) override;
  const FrameFormat& format() const override { return format_; }
  std::string name() const override { return "replay " + reader_->name() + " [" + options_.stream + "]"; }
  FrameSourceStats stats() const override { return log_.stats(); }
  std::vector<SourceEvent> takeEvents() override { return log_.take(); }

  [[nodiscard]] std::size_t frameCount() const { return frames_.size(); }
  [[nodiscard]] std::size_t position() const { return pos_; }
  /// The next frame delivered is the `k`-th of the stream.
  [[nodiscard]] Status seekToFrame(std::size_t k);
  /// The next frame delivered is the first stamped at or after `t`.
  [[nodiscard]] Status seek(Timestamp t);
  [[nodiscard]] Timestamp frameStamp(std::size_t k) const { return stamps_[k]; }
  /// Laps completed (with `loop`).
  [[nodiscard]] std::uint64_t laps() const { return lap_; }

 private:
  struct Pool {
    Mutex mutex;
    CondVar cv;
    std::size_t outstanding FL_GUARDED_BY(mutex) = 0;
  };
  ReplayFrameSource(std::shared_ptr<const RecordingReader> reader, ReplayOptions options);
  std::shared_ptr<const RecordingReader> reader_;
  ReplayOptions options_;
  std::vector<RecordRef> frames_;  ///< this stream's frame records
  std::vector<Timestamp> stamps_;
  FrameFormat format_;
  std::size_t pos_ = 0;
  std::uint64_t lap_ = 0;
  std::uint32_t sequenceSpan_ = 0;  ///< last minus first sequence number, plus one: a continued lap's offset
  bool started_ = false;
  bool endReported_ = false;
  ReplayClock clock_;
  EventLog log_;
  SequenceTracker tracker_;
  std::shared_ptr<Pool> pool_ = std::make_shared<Pool>();
};

/// Samples of one kind (IMU samples, GPIO events) in file order, paced like frames. Bad records are skipped and
/// listed in problems(). Plain readers; see ImuReplaySource for the ImuSource interface.
template <class T>
class SampleReplay {
 public:
  SampleReplay(std::shared_ptr<const RecordingReader> reader, ReplayPace pace = ReplayPace::AsFastAsPossible,
               double speed = 1.0, std::shared_ptr<ReplayEpoch> epoch = nullptr);
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] const std::vector<std::string>& problems() const { return problems_; }
  /// The next sample, waiting at most `timeout` for it to fall due. nullopt: end of stream, or not due yet
  /// (then `*timedOut` is set).
  [[nodiscard]] std::optional<T> next(std::chrono::nanoseconds timeout, bool* timedOut = nullptr);
  void seek(Timestamp t);
  [[nodiscard]] const std::vector<T>& all() const { return samples_; }
  /// Never ends: after the last sample the first comes again, stamped `shift` later per lap (see
  /// ReplayOptions::lapShift; a positive shift).
  void loopWithShift(Duration shift) { lapShift_ = shift; }

 private:
  std::vector<T> samples_;
  std::vector<std::string> problems_;
  std::size_t pos_ = 0;
  std::uint64_t lap_ = 0;
  Duration lapShift_{0};
  ReplayClock clock_;
};

/// The lap shift that keeps a looped recording's streams (every frame stream, the IMU samples, the GPIO events) in
/// step: from the earliest to the latest stamp of any of them, plus one frame interval of the first frame stream (its
/// span over its frame count less one), so a lap's first frame follows the last lap's last as the recorded ones
/// follow each other. Zero for a recording with no stamps.
[[nodiscard]] Duration lapPeriod(const RecordingReader& reader);

using ImuReplay = SampleReplay<ImuSample>;
using GpioReplay = SampleReplay<GpioEvent>;

}  // namespace facelight::drivers::recording
