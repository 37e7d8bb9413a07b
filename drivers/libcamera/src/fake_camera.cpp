#include "facelight/drivers/libcamera/fake_camera.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <thread>

#include "facelight/core/sync.hpp"

namespace facelight::drivers::libcam {

namespace lc = libcamera;

namespace {

unsigned bytesPerRow(const lc::PixelFormat& pf, unsigned width) {
  if (pf == lc::formats::YUYV) return 2 * width;
  if (pf == lc::formats::RGB888 || pf == lc::formats::BGR888) return 3 * width;
  return width;  // NV12 (Y plane), R8, MJPEG (nominal)
}

unsigned frameBytes(const lc::PixelFormat& pf, unsigned stride, unsigned height) {
  if (pf == lc::formats::NV12) return stride * height + stride * ((height + 1) / 2);
  return stride * height;
}

}  // namespace

struct FakeLibcameraBackend::State {
  FakeCameraConfig config;
  mutable Mutex mutex;
  CondVar cv;
  bool present FL_GUARDED_BY(mutex) = true;
  bool acquired FL_GUARDED_BY(mutex) = false;
  FakeCameraStats stats FL_GUARDED_BY(mutex);
};

namespace {

class FakeHandle final : public CameraHandle {
 public:
  explicit FakeHandle(std::shared_ptr<FakeLibcameraBackend::State> s) : s_(std::move(s)) {}
  ~FakeHandle() override {
    stop();
    for (int fd : fds_) ::close(fd);
    Lock lock(s_->mutex);
    s_->acquired = false;
    ++s_->stats.releases;
  }
  FakeHandle(const FakeHandle&) = delete;
  FakeHandle& operator=(const FakeHandle&) = delete;

  StreamOutcome validate(const StreamWish& wish) override {
    StreamOutcome out;
    out.offered = lc::StreamFormats(s_->config.offered);
    if (s_->config.offered.empty()) return out;
    out.status = lc::CameraConfiguration::Valid;
    auto it = s_->config.offered.find(wish.pixelFormat);
    if (it == s_->config.offered.end()) {
      it = s_->config.offered.begin();
      out.status = lc::CameraConfiguration::Adjusted;
    }
    out.pixelFormat = it->first;
    const lc::SizeRange& r = it->second.front();
    out.size = {std::clamp(wish.size.width, r.min.width, r.max.width),
                std::clamp(wish.size.height, r.min.height, r.max.height)};
    if (out.size != wish.size) out.status = lc::CameraConfiguration::Adjusted;
    out.bufferCount = std::max(wish.bufferCount, 2U);
    out.stride = bytesPerRow(out.pixelFormat, out.size.width);
    out.frameSize = frameBytes(out.pixelFormat, out.stride, out.size.height);
    chosen_ = out;
    return out;
  }
  int configure() override {
    if (!present()) return -ENODEV;
    return chosen_.status == lc::CameraConfiguration::Invalid ? -EINVAL : 0;
  }
  Result<std::vector<std::vector<BufferPlane>>> allocate() override {
    if (!present()) return makeError("FrameBufferAllocator::allocate: " + std::string(std::strerror(ENODEV)));
    std::vector<std::vector<BufferPlane>> out;
    for (unsigned i = 0; i < chosen_.bufferCount; ++i) {
      const int fd = ::memfd_create("facelight-fake-libcamera", MFD_CLOEXEC);
      if (fd < 0 || ::ftruncate(fd, chosen_.frameSize) != 0) {
        if (fd >= 0) ::close(fd);
        return makeError(std::string("memfd: ") + std::strerror(errno));
      }
      fds_.push_back(fd);
      auto& planes = out.emplace_back();
      if (chosen_.pixelFormat == lc::formats::NV12) {  // libcamera's NV12: two planes of one dmabuf
        const std::size_t y = std::size_t{chosen_.stride} * chosen_.size.height;
        planes.push_back({fd, 0, y});
        planes.push_back({fd, y, chosen_.frameSize - y});
      } else {
        planes.push_back({fd, 0, chosen_.frameSize});
      }
    }
    return out;
  }
  void setHandlers(std::function<void(Completion)> onComplete, std::function<void()> onDisconnect) override {
    Lock lock(s_->mutex);
    onComplete_ = std::move(onComplete);
    onDisconnect_ = std::move(onDisconnect);
  }
  int start(const lc::ControlList* controls) override {
    {
      Lock lock(s_->mutex);
      if (!s_->present) return -ENODEV;
      if (running_) return -EBUSY;
      if (controls)
        for (const auto& [id, v] : *controls) s_->stats.applied.set(id, v);
      running_ = true;
      s_->stats.running = true;
      quit_ = false;
    }
    worker_ = std::thread([this] { run(); });
    return 0;
  }
  int queue(std::uint64_t cookie, const lc::ControlList& controls) override {
    {
      Lock lock(s_->mutex);
      if (!s_->present) return -ENODEV;
      if (!running_ || cookie >= fds_.size()) return -EINVAL;
      if (std::find(queued_.begin(), queued_.end(), cookie) != queued_.end()) return -EBUSY;
      for (const auto& [id, v] : controls) s_->stats.applied.set(id, v);
      queued_.push_back(cookie);
    }
    s_->cv.notifyAll();
    return 0;
  }
  void stop() override {
    std::deque<std::uint64_t> cancelled;
    std::function<void(Completion)> h;
    {
      Lock lock(s_->mutex);
      if (!running_) return;
      running_ = false;
      s_->stats.running = false;
      quit_ = true;
      cancelled.swap(queued_);
      h = onComplete_;
    }
    s_->cv.notifyAll();
    if (worker_.joinable()) worker_.join();
    for (std::uint64_t c : cancelled) {  // as libcamera: cancelled requests complete before stop() returns
      Completion x;
      x.cookie = c;
      x.status = lc::Request::RequestCancelled;
      x.frameStatus = lc::FrameMetadata::FrameCancelled;
      {
        Lock lock(s_->mutex);
        ++s_->stats.cancelled;
      }
      if (h) h(std::move(x));
    }
  }

 private:
  bool present() const {
    Lock lock(s_->mutex);
    return s_->present;
  }
  void run() {
    const FakeCameraConfig& cfg = s_->config;
    bool disconnectSent = false;
    for (;;) {
      Completion c;
      std::function<void(Completion)> complete;
      std::function<void()> disconnect;
      {
        Lock lock(s_->mutex);
        (void)s_->cv.waitFor(lock, cfg.interval, [&]() FL_REQUIRES(s_->mutex) { return quit_; });
        if (quit_) return;
        if (!s_->present) {
          if (disconnectSent) continue;
          disconnectSent = true;
          disconnect = onDisconnect_;
        } else if (cfg.unplugAfter && frames_ >= *cfg.unplugAfter) {
          s_->present = false;
          continue;
        } else if (queued_.empty()) {
          continue;
        } else {
          c.cookie = queued_.front();
          queued_.pop_front();
          const std::uint32_t seq = frames_++;
          c.sequence = seq;
          c.frameStatus = cfg.errorFrame && *cfg.errorFrame == seq ? lc::FrameMetadata::FrameError
                                                                   : lc::FrameMetadata::FrameSuccess;
          const std::int64_t ts = cfg.sensorEpoch_ns + static_cast<std::int64_t>(seq) * cfg.sensorStep_ns;
          c.timestamp_ns = static_cast<std::uint64_t>(ts) + 150'000;  // buffer done a little after exposure start
          c.bytesUsed = std::vector<unsigned>(
              chosen_.pixelFormat == lc::formats::NV12 ? 2 : 1,
              chosen_.pixelFormat == lc::formats::NV12 ? chosen_.stride * chosen_.size.height : chosen_.frameSize);
          if (chosen_.pixelFormat == lc::formats::NV12) c.bytesUsed[1] = chosen_.frameSize - c.bytesUsed[0];
          const lc::ControlList& a = s_->stats.applied;
          const bool ae = a.get(lc::controls::AeEnable).value_or(true);
          const bool awb = a.get(lc::controls::AwbEnable).value_or(true);
          c.metadata.set(lc::controls::SensorTimestamp, ts);
          c.metadata.set(lc::controls::AeEnable, ae);
          c.metadata.set(lc::controls::AwbEnable, awb);
          c.metadata.set(lc::controls::ExposureTime,
                         ae ? cfg.autoExposure_us : a.get(lc::controls::ExposureTime).value_or(cfg.autoExposure_us));
          c.metadata.set(lc::controls::AnalogueGain,
                         ae ? cfg.autoGain : a.get(lc::controls::AnalogueGain).value_or(cfg.autoGain));
          if (awb) {
            c.metadata.set(lc::controls::ColourTemperature, cfg.autoColourTemperature_K);
            const float gains[2] = {1.9F, 1.6F};
            c.metadata.set(lc::controls::ColourGains, lc::Span<const float, 2>(gains));
          } else if (auto g = a.get(lc::controls::ColourGains)) {
            const float gains[2] = {(*g)[0], (*g)[1]};
            c.metadata.set(lc::controls::ColourGains, lc::Span<const float, 2>(gains));
          }
          ++s_->stats.completed;
          complete = onComplete_;
        }
      }
      if (disconnect) {
        disconnect();
        continue;
      }
      // The frame's pixels: every byte is the sequence number (what the capture reads back is this frame's).
      const int fd = fds_[c.cookie];
      if (void* m = ::mmap(nullptr, chosen_.frameSize, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0); m != MAP_FAILED) {
        std::memset(m, static_cast<int>(c.sequence & 0xFF), chosen_.frameSize);
        ::munmap(m, chosen_.frameSize);
      }
      if (complete) complete(std::move(c));
    }
  }

  std::shared_ptr<FakeLibcameraBackend::State> s_;
  StreamOutcome chosen_;
  std::vector<int> fds_;
  std::thread worker_;
  std::deque<std::uint64_t> queued_ FL_GUARDED_BY(s_->mutex);
  bool running_ FL_GUARDED_BY(s_->mutex) = false;
  bool quit_ FL_GUARDED_BY(s_->mutex) = false;
  std::uint32_t frames_ FL_GUARDED_BY(s_->mutex) = 0;
  std::function<void(Completion)> onComplete_ FL_GUARDED_BY(s_->mutex);
  std::function<void()> onDisconnect_ FL_GUARDED_BY(s_->mutex);
};

}  // namespace

FakeLibcameraBackend::FakeLibcameraBackend(std::vector<FakeCameraConfig> cameras) {
  for (auto& c : cameras) {
    auto s = std::make_shared<State>();
    s->config = std::move(c);
    cameras_.push_back(std::move(s));
  }
}

FakeLibcameraBackend::~FakeLibcameraBackend() = default;

Result<std::vector<CameraEntry>> FakeLibcameraBackend::cameras() {
  std::vector<CameraEntry> out;
  for (const auto& s : cameras_) {
    Lock lock(s->mutex);
    if (s->present) out.push_back(s->config.entry);
  }
  return out;
}

Result<std::unique_ptr<CameraHandle>> FakeLibcameraBackend::acquire(const std::string& id) {
  for (const auto& s : cameras_) {
    if (s->config.entry.id != id) continue;
    Lock lock(s->mutex);
    if (!s->present) break;
    if (s->acquired) return makeError("libcamera: acquire " + id + ": " + std::strerror(EBUSY));
    s->acquired = true;
    ++s->stats.acquires;
    return std::unique_ptr<CameraHandle>(std::make_unique<FakeHandle>(s));
  }
  return makeError("libcamera: no camera " + id + " (gone?)");
}

void FakeLibcameraBackend::unplug(const std::string& id) {
  for (const auto& s : cameras_) {
    if (s->config.entry.id != id) continue;
    {
      Lock lock(s->mutex);
      s->present = false;
    }
    s->cv.notifyAll();
  }
}

FakeCameraStats FakeLibcameraBackend::stats(const std::string& id) const {
  for (const auto& s : cameras_) {
    if (s->config.entry.id != id) continue;
    Lock lock(s->mutex);
    return s->stats;
  }
  return {};
}

}  // namespace facelight::drivers::libcam
