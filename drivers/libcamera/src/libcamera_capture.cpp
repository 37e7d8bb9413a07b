#include "facelight/drivers/libcamera/libcamera_capture.hpp"

#include <sys/mman.h>
#include <time.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <map>

#include "facelight/core/sync.hpp"

namespace facelight::drivers::libcam {

namespace lc = libcamera;

namespace {

std::optional<lc::PixelFormat> toLibcamera(std::uint32_t code) {
  switch (code) {
    case fourcc::kNv12:
    case fourcc::kNv12M: return lc::formats::NV12;
    case fourcc::kYuyv: return lc::formats::YUYV;
    case fourcc::kMjpeg: return lc::formats::MJPEG;
    case fourcc::kGrey: return lc::formats::R8;
    case fourcc::kBgr24: return lc::formats::RGB888;  // DRM RGB888 is B, G, R in memory
    case fourcc::kRgb24: return lc::formats::BGR888;
    default: return std::nullopt;
  }
}

std::int64_t clockNs(clockid_t id) {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// The mmap'd planes of every buffer, unmapped when the last holder goes.
struct Mappings {
  struct Plane {
    std::uint8_t* base = nullptr;  ///< already includes the plane's offset
    std::size_t length = 0;
    int fd = -1;
    std::size_t offset = 0;
  };
  std::vector<std::vector<Plane>> buffers;  ///< by cookie
  std::vector<std::pair<void*, std::size_t>> unmaps;
  Mappings() = default;
  Mappings(const Mappings&) = delete;
  Mappings& operator=(const Mappings&) = delete;
  ~Mappings() {
    for (auto& [addr, len] : unmaps) ::munmap(addr, len);
  }
};

}  // namespace

Timestamp boottimeToMonotonic(std::int64_t boottime_ns) {
  const std::int64_t offset = clockNs(CLOCK_BOOTTIME) - clockNs(CLOCK_MONOTONIC);
  return Timestamp{Duration{boottime_ns - offset}};
}

struct LibcameraCapture::Impl {
  // Declared first, destroyed last: the camera is stopped, freed and released (handle) before the maps go.
  Mappings maps;
  std::unique_ptr<CameraHandle> handle;
  Mutex mutex;
  CondVar cv;
  std::deque<Completion> completed FL_GUARDED_BY(mutex);
  std::size_t queued FL_GUARDED_BY(mutex) = 0;
  bool running FL_GUARDED_BY(mutex) = false;
  bool disconnected FL_GUARDED_BY(mutex) = false;
  lc::ControlList pending FL_GUARDED_BY(mutex);  ///< applied with the next queued request

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    stopCamera();
    handle.reset();  // stop (no-op now), requests, allocator, release
  }

  void onCompleted(Completion c) {
    {
      Lock lock(mutex);
      if (queued > 0) --queued;
      if (c.status == lc::Request::RequestCancelled || !running) return;
      completed.push_back(std::move(c));
    }
    cv.notifyOne();
  }
  void onDisconnected() {
    {
      Lock lock(mutex);
      disconnected = true;
    }
    cv.notifyAll();
  }
  /// Queues the request of buffer `cookie` with the pending controls (any thread).
  void requeue(std::uint64_t cookie) {
    Lock lock(mutex);
    if (!running || disconnected) return;
    lc::ControlList controls = pending;
    pending.clear();
    if (handle->queue(cookie, controls) == 0) ++queued;
  }
  void stopCamera() {
    bool was;
    {
      Lock lock(mutex);
      was = running;
      running = false;
      completed.clear();
    }
    if (was) handle->stop();  // cancelled requests complete in here (ignored: not running)
    Lock lock(mutex);
    queued = 0;
  }
  Status startCamera(const lc::ControlList* controls, std::size_t buffers) {
    if (int r = handle->start(controls); r < 0) return makeError(std::string("start: ") + std::strerror(-r));
    Lock lock(mutex);
    running = true;
    for (std::size_t i = 0; i < buffers; ++i)
      if (handle->queue(i, lc::ControlList()) == 0) ++queued;
    return {};
  }
};

Result<std::vector<std::string>> listCameras(std::shared_ptr<CameraBackend> backend) {
  if (!backend) backend = libcameraBackend();
  auto cams = backend->cameras();
  if (!cams) return cams.error();
  std::vector<std::string> out;
  for (const auto& c : *cams) out.push_back(c.id + (c.model.empty() ? "" : " (" + c.model + ")"));
  return out;
}

LibcameraCapture::LibcameraCapture(LibcameraConfig config) : config_(std::move(config)) {
  if (!config_.backend) config_.backend = libcameraBackend();
}

LibcameraCapture::~LibcameraCapture() { stop(); }

std::string LibcameraCapture::name() const {
  return "libcamera " + (config_.cameraId.empty() ? std::string("(the only camera)") : config_.cameraId) + " [" +
         config_.stream + "]";
}

Status LibcameraCapture::start() {
  if (impl_) return {};
  disconnected_ = false;
  return open();
}

Status LibcameraCapture::open() {
  if (config_.bufferCount < 2 || config_.width <= 0 || config_.height <= 0 || config_.stallTimeout.count() <= 0 ||
      !(config_.fps >= 0 && config_.fps <= 1000))
    return makeError(name() + ": invalid configuration (buffers >= 2, positive size and stall timeout, fps 0-1000)");
  const auto pf = toLibcamera(config_.fourcc);
  if (!pf) return makeError(name() + ": format " + fourccToString(config_.fourcc) + " has no libcamera equivalent");
  auto cams = config_.backend->cameras();
  if (!cams) return makeError(name() + ": " + cams.error().message);
  auto entry = selectCamera(*cams, config_.cameraId);
  if (!entry) return makeError(name() + ": " + entry.error().message);
  chosen_ = entry->id + (entry->model.empty() ? "" : " (" + entry->model + ")");
  auto handle = config_.backend->acquire(entry->id);
  if (!handle) return makeError(name() + ": " + handle.error().message);
  auto impl = std::make_shared<Impl>();
  impl->handle = std::move(*handle);

  const lc::Size wanted(static_cast<unsigned>(config_.width), static_cast<unsigned>(config_.height));
  const StreamOutcome sc = impl->handle->validate({*pf, wanted, config_.bufferCount});
  const std::string asked = pf->toString() + " " + wanted.toString();
  if (sc.status == lc::CameraConfiguration::Invalid)
    return makeError(name() + ": " + chosen_ + " refuses " + asked + "; it offers " + describeOffer(sc.offered));
  if (sc.pixelFormat != *pf || sc.size != wanted)
    return makeError(name() + ": " + chosen_ + " does not give " + asked + " (it would give " +
                     sc.pixelFormat.toString() + " " + sc.size.toString() + "); it offers " +
                     describeOffer(sc.offered));
  if (int r = impl->handle->configure(); r < 0)
    return makeError(name() + ": configure " + asked + ": " + std::strerror(-r));
  auto buffers = impl->handle->allocate();
  if (!buffers) return makeError(name() + ": " + buffers.error().message);
  if (buffers->empty()) return makeError(name() + ": the allocator gave no buffers");

  // Map every buffer's planes (planes of one buffer often share one dmabuf at different offsets).
  for (const auto& buf : *buffers) {
    std::map<int, std::pair<std::uint8_t*, std::size_t>> byFd;
    for (const auto& p : buf) {
      auto& e = byFd[p.fd];
      e.second = std::max(e.second, p.offset + p.length);
    }
    for (auto& [fd, e] : byFd) {
      void* m = ::mmap(nullptr, e.second, PROT_READ, MAP_SHARED, fd, 0);
      if (m == MAP_FAILED)
        return makeError(name() + ": mmap of a " + std::to_string(e.second) + "-byte buffer: " + std::strerror(errno));
      impl->maps.unmaps.emplace_back(m, e.second);
      e.first = static_cast<std::uint8_t*>(m);
    }
    auto& planes = impl->maps.buffers.emplace_back();
    for (const auto& p : buf) planes.push_back({byFd[p.fd].first + p.offset, p.length, p.fd, p.offset});
  }

  // The format as the camera gives it.
  FrameFormat ff;
  ff.width = static_cast<int>(sc.size.width);
  ff.height = static_cast<int>(sc.size.height);
  const std::size_t nplanes = buffers->front().size();
  if (sc.pixelFormat == lc::formats::NV12) {
    // Two planes of one dmabuf, UV right after Y: the single-buffer NV12 layout; else two separate planes.
    const auto& b0 = impl->maps.buffers.front();
    const bool contiguous =
        nplanes == 2 && b0[0].fd == b0[1].fd && b0[1].offset == b0[0].offset + std::size_t{sc.stride} * sc.size.height;
    if (nplanes == 1 || contiguous) {
      ff.fourcc = fourcc::kNv12;
      ff.planes = {{sc.stride, sc.frameSize}};
    } else {
      ff.fourcc = fourcc::kNv12M;
      ff.planes = {{sc.stride, sc.stride * sc.size.height}, {sc.stride, sc.stride * ((sc.size.height + 1) / 2)}};
    }
  } else {
    ff.fourcc = config_.fourcc;
    ff.planes = {{isCompressed(ff.fourcc) ? 0U : sc.stride, sc.frameSize}};
  }
  if (Status s = ff.validate(); !s) return makeError(name() + ": " + s.error().message);
  format_ = ff;

  Impl* raw = impl.get();
  impl->handle->setHandlers([raw](Completion c) { raw->onCompleted(std::move(c)); }, [raw] { raw->onDisconnected(); });
  // The board's controls and frame rate go with start().
  lc::ControlList initial;
  const LibcameraControls& c = config_.controls;
  if (c.autoExposure) initial.set(lc::controls::AeEnable, *c.autoExposure);
  if (c.exposure_us) {
    if (*c.exposure_us <= 0) return makeError(name() + ": exposure must be positive");
    initial.set(lc::controls::ExposureTime, *c.exposure_us);
  }
  if (c.analogueGain) {
    if (!(*c.analogueGain >= 1.0F)) return makeError(name() + ": analogue gain must be >= 1");
    initial.set(lc::controls::AnalogueGain, *c.analogueGain);
  }
  if (c.autoWhiteBalance) initial.set(lc::controls::AwbEnable, *c.autoWhiteBalance);
  if (c.colourGains) {
    const float g[2] = {(*c.colourGains)[0], (*c.colourGains)[1]};
    if (!(g[0] > 0 && g[1] > 0)) return makeError(name() + ": colour gains must be positive");
    initial.set(lc::controls::ColourGains, lc::Span<const float, 2>(g));
  }
  if (config_.fps > 0) {
    const auto d = static_cast<std::int64_t>(std::llround(1e6 / config_.fps));
    const std::int64_t limits[2] = {d, d};
    initial.set(lc::controls::FrameDurationLimits, lc::Span<const std::int64_t, 2>(limits));
  }
  if (Status s = impl->startCamera(initial.empty() ? nullptr : &initial, impl->maps.buffers.size()); !s)
    return makeError(name() + ": " + s.error().message);
  tracker_.reset();
  impl_ = std::move(impl);
  return {};
}

void LibcameraCapture::stop() {
  if (impl_) impl_->stopCamera();
  impl_.reset();  // held frames keep the rest alive; the last one releases the camera
}

Status LibcameraCapture::setControls(const ControlSettings& c) {
  if (!impl_) return makeError(name() + ": setControls before start()");
  if (c.whiteBalance_K)
    return makeError(name() + ": libcamera 0.0.3 cannot set a white-balance temperature (AwbEnable + ColourGains)");
  if (c.exposure_us && *c.exposure_us <= 0) return makeError(name() + ": exposure must be positive");
  Lock lock(impl_->mutex);
  if (c.autoExposure) impl_->pending.set(lc::controls::AeEnable, *c.autoExposure);
  if (c.exposure_us) impl_->pending.set(lc::controls::ExposureTime, *c.exposure_us);
  if (c.gain) impl_->pending.set(lc::controls::AnalogueGain, static_cast<float>(*c.gain));
  if (c.autoWhiteBalance) impl_->pending.set(lc::controls::AwbEnable, *c.autoWhiteBalance);
  return {};
}

NextFrame LibcameraCapture::reconnect() {
  const auto now = std::chrono::steady_clock::now();
  if (now - lastReconnectTry_ < config_.reconnectInterval)
    return {NextStatus::Disconnected, {}, name() + ": camera disconnected"};
  lastReconnectTry_ = now;
  if (Status s = open(); !s) return {NextStatus::Disconnected, {}, name() + ": camera disconnected"};
  disconnected_ = false;
  log_.record({SourceEventKind::Reconnected, monotonicNow(), 1, name() + ": " + chosen_ + " streams again"});
  return {NextStatus::Timeout, {}, {}};
}

NextFrame LibcameraCapture::next(std::chrono::milliseconds timeout) {
  if (!impl_ && disconnected_) {
    NextFrame r = reconnect();
    if (!impl_) return r;
  }
  if (!impl_) return {NextStatus::Failed, {}, name() + ": next() before start()"};
  Impl& im = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int restarts = 0;
  bool exhaustedReported = false;
  for (;;) {
    Lock lock(im.mutex);
    const auto stallAt = std::chrono::steady_clock::now() + config_.stallTimeout;
    (void)im.cv.waitUntil(lock, std::min(deadline, stallAt),
                          [&]() FL_REQUIRES(im.mutex) { return !im.completed.empty() || im.disconnected; });
    if (im.disconnected) {
      lock.unlock();
      log_.record({SourceEventKind::Disconnected, monotonicNow(), 1, name() + ": " + chosen_ + " disconnected"});
      stop();  // stop, free, release now; mapped planes stay while frames are held
      disconnected_ = true;
      lastReconnectTry_ = std::chrono::steady_clock::now();
      return {NextStatus::Disconnected, {}, name() + ": camera disconnected"};
    }
    if (im.completed.empty()) {
      const bool starved = im.queued == 0;
      lock.unlock();
      if (std::chrono::steady_clock::now() >= deadline) return {NextStatus::Timeout, {}, {}};
      if (starved) {
        if (!exhaustedReported)
          log_.record({SourceEventKind::PoolExhausted, monotonicNow(), 1, name() + ": every buffer is held"});
        exhaustedReported = true;
        continue;  // consumers hold every buffer: back-pressure, not a stall
      }
      log_.record({SourceEventKind::Stall, monotonicNow(), 1,
                   name() + ": no frame for " + std::to_string(config_.stallTimeout.count()) + " ms"});
      if (++restarts > config_.maxRestarts) return {NextStatus::Failed, {}, name() + ": camera stalled"};
      im.stopCamera();
      if (Status s = im.startCamera(nullptr, im.maps.buffers.size()); !s)
        return {NextStatus::Failed, {}, name() + ": restart: " + s.error().message};
      log_.record({SourceEventKind::StreamRestarted, monotonicNow(), 1, name() + ": stop/start after a stall"});
      continue;
    }
    Completion r = std::move(im.completed.front());
    im.completed.pop_front();
    lock.unlock();
    if (r.cookie >= im.maps.buffers.size()) continue;
    if (r.frameStatus != lc::FrameMetadata::FrameSuccess) {
      log_.record({SourceEventKind::CorruptFrame, monotonicNow(), 1,
                   name() + " frame #" + std::to_string(r.sequence) + ": completed with an error"});
      im.requeue(r.cookie);
      continue;
    }
    FrameInfo fi;
    fi.stream = config_.stream;
    fi.format = format_;
    fi.sequence = r.sequence;
    const auto ts = r.metadata.get(lc::controls::SensorTimestamp);
    const std::int64_t sensor_ns = ts ? *ts : static_cast<std::int64_t>(r.timestamp_ns);
    fi.stamp =
        config_.sensorClock == SensorClock::Boottime ? boottimeToMonotonic(sensor_ns) : Timestamp{Duration{sensor_ns}};
    if (auto v = r.metadata.get(lc::controls::ExposureTime)) fi.controls.exposure_us = *v;
    if (auto v = r.metadata.get(lc::controls::AnalogueGain)) fi.controls.analogueGain = *v;
    if (auto v = r.metadata.get(lc::controls::ColourTemperature)) fi.controls.whiteBalance_K = *v;
    if (auto v = r.metadata.get(lc::controls::AeEnable)) fi.controls.autoExposure = *v;
    if (auto v = r.metadata.get(lc::controls::AwbEnable)) fi.controls.autoWhiteBalance = *v;
    std::vector<FramePlane> planes;
    const auto& maps = im.maps.buffers[r.cookie];
    if (format_.planes.size() == 1 && maps.size() == 2) {  // NV12 in one buffer: Y then UV, one view
      std::size_t used = 0;
      for (std::size_t p = 0; p < 2; ++p) used += p < r.bytesUsed.size() ? r.bytesUsed[p] : maps[p].length;
      planes.push_back({maps[0].base, std::min(used, maps[0].length + maps[1].length), format_.planes[0].stride,
                        maps[0].fd, maps[0].offset});
    } else {
      for (std::size_t p = 0; p < maps.size() && p < format_.planes.size(); ++p) {
        const std::size_t used =
            p < r.bytesUsed.size() ? std::min<std::size_t>(r.bytesUsed[p], maps[p].length) : maps[p].length;
        planes.push_back({maps[p].base, used, format_.planes[p].stride, maps[p].fd, maps[p].offset});
      }
    }
    if (isCompressed(format_.fourcc) &&
        (planes[0].bytesUsed < 4 || planes[0].data[0] != 0xFF || planes[0].data[1] != 0xD8)) {
      log_.record({SourceEventKind::CorruptFrame, fi.stamp, 1, name() + ": MJPEG frame without SOI marker"});
      im.requeue(r.cookie);
      continue;
    }
    (void)tracker_.observe(fi.sequence, fi.stamp, name(), log_);
    log_.countFrame();
    std::shared_ptr<Impl> keep = impl_;
    const std::uint64_t cookie = r.cookie;
    return {NextStatus::Frame,
            Frame::make(
                std::move(fi), std::move(planes), [keep, cookie] { keep->requeue(cookie); }, keep),
            {}};
  }
}

}  // namespace facelight::drivers::libcam
