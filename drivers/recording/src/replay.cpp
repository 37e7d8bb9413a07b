#include "facelight/drivers/recording/replay.hpp"

#include <algorithm>
#include <thread>

#include "facelight/core/checked.hpp"

namespace facelight::drivers::recording {

std::pair<Timestamp, Timestamp> ReplayEpoch::anchor(Timestamp stamp, Timestamp wallNow) {
  Lock lock(mutex_);
  if (!origin_) origin_.emplace(stamp, wallNow);
  return *origin_;
}

std::optional<std::pair<Timestamp, Timestamp>> ReplayEpoch::origin() const {
  Lock lock(mutex_);
  return origin_;
}

void ReplayEpoch::reset() {
  Lock lock(mutex_);
  origin_.reset();
}

Duration ReplayClock::untilDue(Timestamp stamp) {
  if (pace_ == ReplayPace::AsFastAsPossible) return Duration{0};
  const Timestamp now = monotonicNow();
  if (epoch_ && !started_) {
    started_ = true;
    std::tie(firstStamp_, wallStart_) = epoch_->anchor(stamp, now);
  }
  if (!started_) {
    started_ = true;
    firstStamp_ = stamp;
    wallStart_ = now;
    return Duration{0};
  }
  // Saturating throughout: the stamps are the file's and the speed the caller's (a record years away is due in
  // years, never at an overflowed instant; a double beyond the i64 range is clamped, not undefined behaviour).
  const Duration offset =
      checked::durationSat(static_cast<double>(checked::diffSat(stamp, firstStamp_).count()) / speed_);
  const Timestamp due = checked::plusSat(wallStart_, offset);
  return due > now ? checked::diffSat(due, now) : Duration{0};
}

ReplayFrameSource::ReplayFrameSource(std::shared_ptr<const RecordingReader> reader, ReplayOptions options)
    : reader_(std::move(reader)), options_(std::move(options)), clock_(options_.pace, options_.speed, options_.epoch) {}

Result<std::unique_ptr<ReplayFrameSource>> ReplayFrameSource::create(std::shared_ptr<const RecordingReader> reader,
                                                                     ReplayOptions options) {
  if (!reader) return makeError("replay: no recording");
  if (options.poolSize == 0) return makeError("replay " + reader->name() + ": pool size must be at least 1");
  if (!(options.speed >= kMinReplaySpeed && options.speed <= kMaxReplaySpeed))  // NaN too
    return makeError("replay " + reader->name() + ": speed " + std::to_string(options.speed) + " is outside " +
                     std::to_string(kMinReplaySpeed) + ".." + std::to_string(kMaxReplaySpeed));
  if (options.stream.empty()) {
    const auto s = reader->streams();
    if (s.empty()) return makeError("replay " + reader->name() + ": the recording holds no frames");
    options.stream = s.front();
  }
  if (options.lapShift < Duration{0})
    return makeError("replay " + reader->name() + ": a negative lap shift would run time backwards");
  std::unique_ptr<ReplayFrameSource> src(new ReplayFrameSource(reader, options));
  std::uint32_t firstSeq = 0, lastSeq = 0;
  for (const RecordRef& r : reader->records()) {
    if (r.type != RecordType::Frame) continue;
    auto f = reader->frame(r);  // its fields only (pread): none of the map's pages is read
    if (!f || f->info.stream != src->options_.stream) continue;  // one that does not decode: its neighbours play
    if (src->frames_.empty()) {
      src->format_ = f->info.format;
      firstSeq = lastSeq = f->info.sequence;
    }
    firstSeq = std::min(firstSeq, f->info.sequence);
    lastSeq = std::max(lastSeq, f->info.sequence);
    src->frames_.push_back(r);
    src->stamps_.push_back(f->info.stamp);
  }
  if (src->frames_.empty())
    return makeError("replay " + reader->name() + ": no decodable frames of stream '" + src->options_.stream + "'");
  src->sequenceSpan_ = lastSeq - firstSeq + 1;  // (wraps to 0 only for a stream using every 32-bit number)
  return src;
}

Status ReplayFrameSource::start() {
  started_ = true;
  endReported_ = false;
  clock_.restart();
  tracker_.reset();
  return {};
}

Status ReplayFrameSource::setControls(const ControlSettings&) {
  return makeError(name() + ": controls of a recording cannot be changed (they are what the device reported)");
}

Status ReplayFrameSource::seekToFrame(std::size_t k) {
  if (k > frames_.size())
    return makeError(name() + ": seek to frame " + std::to_string(k) + " of " + std::to_string(frames_.size()));
  pos_ = k;
  lap_ = 0;
  endReported_ = false;
  clock_.restart();
  tracker_.reset();
  return {};
}

Status ReplayFrameSource::seek(Timestamp t) {
  // Stamps may be out of order (a fault we replay faithfully): take the first at or after t in file order.
  std::size_t k = 0;
  while (k < stamps_.size() && stamps_[k] < t) ++k;
  return seekToFrame(k);
}

NextFrame ReplayFrameSource::next(std::chrono::milliseconds timeout) {
  if (!started_) return {NextStatus::Failed, {}, name() + ": next() before start()"};
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (pos_ >= frames_.size()) {
      if (options_.loop && !frames_.empty()) {
        pos_ = 0;
        ++lap_;
        if (options_.lapShift.count() == 0) clock_.restart();  // else time runs on: the clock keeps its origin
      } else {
        if (!endReported_) {
          endReported_ = true;
          log_.record({SourceEventKind::EndOfStream, monotonicNow(), 1, name() + ": end of recording"});
        }
        return {NextStatus::EndOfStream,
                {},
                name() + ": end of recording after " + std::to_string(frames_.size()) + " frames"};
      }
    }
    // A continued lap's stamps: this lap's shift on the recorded ones (saturating: a shift times a lap count is the
    // caller's, the stamp the file's).
    const Duration shift =
        options_.lapShift.count() == 0
            ? Duration{0}
            : checked::durationSat(static_cast<double>(options_.lapShift.count()) * static_cast<double>(lap_));
    // Pacing: wait for the frame to fall due, never past the caller's timeout.
    const Duration wait = clock_.untilDue(checked::plusSat(stamps_[pos_], shift));
    if (wait.count() > 0) {
      const auto now = std::chrono::steady_clock::now();
      if (now + wait > deadline) {
        std::this_thread::sleep_until(deadline);
        return {NextStatus::Timeout, {}, {}};
      }
      std::this_thread::sleep_for(wait);
    }
    // Pool back-pressure: a slot must be free.
    {
      Pool& pool = *pool_;
      Lock lock(pool.mutex);
      if (pool.outstanding >= options_.poolSize) {
        if (!pool.cv.waitUntil(lock, deadline,
                               [&]() FL_REQUIRES(pool.mutex) { return pool.outstanding < options_.poolSize; })) {
          lock.unlock();
          log_.record({SourceEventKind::PoolExhausted, stamps_[pos_], 1,
                       name() + ": all " + std::to_string(options_.poolSize) + " frames are held by consumers"});
          return {NextStatus::Timeout, {}, {}};
        }
      }
      ++pool.outstanding;
    }
    const RecordRef ref = frames_[pos_++];
    auto view = reader_->frame(ref);
    if (!view) {
      {
        Pool& pool = *pool_;
        Lock lock(pool.mutex);
        --pool.outstanding;
      }
      log_.record({SourceEventKind::CorruptFrame, monotonicNow(), 1, view.error().message});
      continue;
    }
    if (shift.count() != 0) {
      view->info.stamp = checked::plusSat(view->info.stamp, shift);
      view->info.sequence += static_cast<std::uint32_t>(lap_ * sequenceSpan_);  // a device counter: wraps
    }
    tracker_.observe(view->info.sequence, view->info.stamp, name(), log_);
    std::vector<FramePlane> planes;
    planes.reserve(view->planes.size());
    for (std::size_t i = 0; i < view->planes.size(); ++i)
      planes.push_back({view->planes[i].data(), view->planes[i].size(), view->info.format.planes[i].stride, -1, 0});
    auto pool = pool_;
    Frame f = Frame::make(
        std::move(view->info), std::move(planes),
        [pool, reader = reader_, ref] {
          reader->releasePages(ref);  // its pages leave the RSS (read again from the page cache if seen again)
          {
            Lock lock(pool->mutex);
            --pool->outstanding;
          }
          pool->cv.notifyOne();
        },
        reader_);
    log_.countFrame();
    return {NextStatus::Frame, std::move(f), {}};
  }
}

// ---- samples --------------------------------------------------------------------------------------------------

namespace {
Result<ImuSample> decodeSample(const RecordingReader& r, const RecordRef& ref, ImuSample*) { return r.imu(ref); }
Result<GpioEvent> decodeSample(const RecordingReader& r, const RecordRef& ref, GpioEvent*) { return r.gpio(ref); }
constexpr RecordType typeOf(ImuSample*) { return RecordType::Imu; }
constexpr RecordType typeOf(GpioEvent*) { return RecordType::Gpio; }
}  // namespace

template <class T>
SampleReplay<T>::SampleReplay(std::shared_ptr<const RecordingReader> reader, ReplayPace pace, double speed,
                              std::shared_ptr<ReplayEpoch> epoch)
    : clock_(pace, speed, std::move(epoch)) {
  if (!reader) return;
  for (const RecordRef& ref : reader->records()) {
    if (ref.type != typeOf(static_cast<T*>(nullptr))) continue;
    auto s = decodeSample(*reader, ref, static_cast<T*>(nullptr));
    if (s)
      samples_.push_back(std::move(s.value()));
    else
      problems_.push_back(s.error().message);
  }
}

template <class T>
std::optional<T> SampleReplay<T>::next(std::chrono::nanoseconds timeout, bool* timedOut) {
  if (timedOut) *timedOut = false;
  if (pos_ >= samples_.size()) {
    if (lapShift_.count() <= 0 || samples_.empty()) return std::nullopt;
    pos_ = 0;
    ++lap_;
  }
  const Duration shift = checked::durationSat(static_cast<double>(lapShift_.count()) * static_cast<double>(lap_));
  const Duration wait = clock_.untilDue(checked::plusSat(samples_[pos_].stamp, shift));
  if (wait > timeout) {
    std::this_thread::sleep_for(timeout);
    if (timedOut) *timedOut = true;
    return std::nullopt;
  }
  if (wait.count() > 0) std::this_thread::sleep_for(wait);
  T s = samples_[pos_++];
  s.stamp = checked::plusSat(s.stamp, shift);
  return s;
}

template <class T>
void SampleReplay<T>::seek(Timestamp t) {
  pos_ = 0;
  lap_ = 0;
  while (pos_ < samples_.size() && samples_[pos_].stamp < t) ++pos_;
  clock_.restart();
}

Duration lapPeriod(const RecordingReader& reader) {
  std::optional<Timestamp> first, last;
  const auto see = [&](Timestamp t) {
    first = first ? std::min(*first, t) : t;
    last = last ? std::max(*last, t) : t;
  };
  std::string stream0;
  std::optional<Timestamp> stream0First, stream0Last;
  std::size_t stream0Frames = 0;
  for (const RecordRef& r : reader.records()) {
    switch (r.type) {
      case RecordType::Frame: {
        auto f = reader.frame(r);
        if (!f) break;
        see(f->info.stamp);
        if (stream0.empty()) stream0 = f->info.stream;
        if (f->info.stream == stream0) {
          stream0First = stream0First ? std::min(*stream0First, f->info.stamp) : f->info.stamp;
          stream0Last = stream0Last ? std::max(*stream0Last, f->info.stamp) : f->info.stamp;
          ++stream0Frames;
        }
        break;
      }
      case RecordType::Imu:
        if (auto s = reader.imu(r)) see(s->stamp);
        break;
      case RecordType::Gpio:
        if (auto g = reader.gpio(r)) see(g->stamp);
        break;
      default: break;
    }
  }
  if (!first) return Duration{0};
  Duration interval{0};
  if (stream0Frames > 1)
    interval = checked::diffSat(*stream0Last, *stream0First) / static_cast<std::int64_t>(stream0Frames - 1);
  return checked::plusSat(checked::diffSat(*last, *first), interval);
}

template class SampleReplay<ImuSample>;
template class SampleReplay<GpioEvent>;

}  // namespace facelight::drivers::recording
