#pragma once
// The recorded IMU samples as an ImuSource (drivers/imu), so the IMU thread and the AHRS run on a recording exactly
// as on the chip. Undecodable IMU records were skipped when the recording was opened; describe() says how many.
// Thread safety: one consumer thread calls next() (as ImuSource requires).
#include <memory>
#include <string>

#include "facelight/core/checked.hpp"
#include "facelight/drivers/imu_source.hpp"
#include "facelight/drivers/recording/replay.hpp"

namespace facelight::drivers::recording {

class ImuReplaySource final : public ImuSource {
 public:
  ImuReplaySource(std::shared_ptr<const RecordingReader> reader, ReplayPace pace = ReplayPace::AsFastAsPossible,
                  double speed = 1.0, std::shared_ptr<ReplayEpoch> epoch = nullptr)
      : name_(reader ? reader->name() : std::string("(none)")),
        replay_(std::move(reader), pace, speed, std::move(epoch)) {}

  ImuRead next(Duration timeout) override {
    bool timedOut = false;
    auto s = replay_.next(timeout, &timedOut);
    if (s) {
      if (s->stamp < last_) {
        // ImuSource promises non-decreasing stamps: a reordered sample is reported, not passed on.
        ImuRead r{ImuReadStatus::Fault, *s,
                  makeError("replay " + name_ + ": IMU sample " + std::to_string(replay_.position() - 1) +
                            " is stamped " + std::to_string(checked::diffSat(last_, s->stamp).count()) +
                            " ns before its predecessor; skipped")};
        return r;
      }
      last_ = s->stamp;
      return {ImuReadStatus::Sample, *s, {}};
    }
    if (timedOut) return {ImuReadStatus::Timeout, {}, {}};
    return {ImuReadStatus::EndOfStream, {}, {}};
  }
  std::string describe() const override {
    return "replay " + name_ + " (" + std::to_string(replay_.size()) + " IMU samples" +
           (replay_.problems().empty() ? ""
                                       : ", " + std::to_string(replay_.problems().size()) + " bad records skipped") +
           ")";
  }
  /// See SampleReplay::loopWithShift.
  void loopWithShift(Duration shift) { replay_.loopWithShift(shift); }
  void seek(Timestamp t) {
    replay_.seek(t);
    last_ = Timestamp{};
  }

 private:
  std::string name_;
  ImuReplay replay_;
  Timestamp last_{Duration{std::numeric_limits<std::int64_t>::min()}};
};

}  // namespace facelight::drivers::recording
