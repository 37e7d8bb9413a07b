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
  std::unique_ptr<ReplayFrameSource> src(new ReplayFrameSource(reader, options));
  for (const RecordRef& r : reader->records()) {
    if (r.type != RecordType::Frame) continue;
    ByteReader br(reader->payload(r), r.payloadOffset());
    std::string stream;
    if (!br.str16(stream, "stream") || stream != src->options_.stream) continue;
    auto f = reader->frame(r);
    if (!f) continue;  // counted as corrupt when reached; its neighbours still play
    if (src->frames_.empty()) src->format_ = f->info.format;
    src->frames_.push_back(r);
    src->stamps_.push_back(f->info.stamp);
  }
  if (src->frames_.empty())
    return makeError("replay " + reader->name() + ": no decodable frames of stream '" + src->options_.stream + "'");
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
        clock_.restart();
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
    // Pacing: wait for the frame to fall due, never past the caller's timeout.
    const Duration wait = clock_.untilDue(stamps_[pos_]);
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
    tracker_.observe(view->info.sequence, view->info.stamp, name(), log_);
    std::vector<FramePlane> planes;
    planes.reserve(view->planes.size());
    for (std::size_t i = 0; i < view->planes.size(); ++i)
      planes.push_back({view->planes[i].data(), view->planes[i].size(), view->info.format.planes[i].stride, -1, 0});
    auto pool = pool_;
    Frame f = Frame::make(
        std::move(view->info), std::move(planes),
        [pool] {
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
  if (pos_ >= samples_.size()) return std::nullopt;
  const Duration wait = clock_.untilDue(samples_[pos_].stamp);
  if (wait > timeout) {
    std::this_thread::sleep_for(timeout);
    if (timedOut) *timedOut = true;
    return std::nullopt;
  }
  if (wait.count() > 0) std::this_thread::sleep_for(wait);
  return samples_[pos_++];
}

template <class T>
void SampleReplay<T>::seek(Timestamp t) {
  pos_ = 0;
  while (pos_ < samples_.size() && samples_[pos_].stamp < t) ++pos_;
  clock_.restart();
}

template class SampleReplay<ImuSample>;
template class SampleReplay<GpioEvent>;

}  // namespace facelight::drivers::recording
