#include "facelight/drivers/libcamera/libcamera_capture.hpp"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <cstring>
#include <deque>
#include <map>

#include "facelight/core/sync.hpp"

namespace facelight::drivers::libcam {

namespace lc = libcamera;

namespace {

/// libcamera allows one CameraManager per process: every capture shares it while any is alive.
std::shared_ptr<lc::CameraManager> sharedManager(std::string* error) {
  static struct {
    Mutex mutex;
    std::weak_ptr<lc::CameraManager> manager FL_GUARDED_BY(mutex);
  } shared;
  Lock lock(shared.mutex);
  if (auto cm = shared.manager.lock()) return cm;
  auto cm = std::shared_ptr<lc::CameraManager>(new lc::CameraManager(), [](lc::CameraManager* p) {
    p->stop();
    delete p;
  });
  if (int r = cm->start(); r < 0) {
    *error = std::string("libcamera: CameraManager::start: ") + std::strerror(-r);
    return nullptr;
  }
  shared.manager = cm;
  return cm;
}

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

struct Mapping {
  std::uint8_t* base = nullptr;
  std::size_t length = 0;
};

}  // namespace

struct LibcameraCapture::Impl {
  std::shared_ptr<lc::CameraManager> cm;
  std::shared_ptr<lc::Camera> camera;
  std::unique_ptr<lc::CameraConfiguration> config;
  lc::Stream* stream = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  std::map<const lc::FrameBuffer*, std::vector<Mapping>> maps;  // per plane (base already includes the offset)
  std::vector<std::pair<void*, std::size_t>> unmaps;
  Mutex mutex;
  CondVar cv;
  std::deque<lc::Request*> completed FL_GUARDED_BY(mutex);
  std::size_t queued FL_GUARDED_BY(mutex) = 0;
  bool running FL_GUARDED_BY(mutex) = false;
  bool disconnected FL_GUARDED_BY(mutex) = false;
  lc::ControlList pending FL_GUARDED_BY(mutex);  ///< applied with the next queued request
  bool acquired = false;

  void onCompleted(lc::Request* r) {
    {
      Lock lock(mutex);
      if (queued > 0) --queued;
      if (r->status() == lc::Request::RequestCancelled) return;
      completed.push_back(r);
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
  /// Re-queues a request whose frame was released (any thread).
  void requeue(lc::Request* r) {
    Lock lock(mutex);
    if (!running || disconnected) return;
    r->reuse(lc::Request::ReuseBuffers);
    if (!pending.empty()) {
      r->controls().merge(pending);
      pending.clear();
    }
    if (camera->queueRequest(r) == 0) ++queued;
  }
  void stopCamera() {
    bool was;
    {
      Lock lock(mutex);
      was = running;
      running = false;
      completed.clear();
      queued = 0;
    }
    if (was) camera->stop();
  }
  ~Impl() {
    stopCamera();
    if (camera) {
      camera->requestCompleted.disconnect(this);
      camera->disconnected.disconnect(this);
    }
    requests.clear();
    for (auto& [addr, len] : unmaps) ::munmap(addr, len);
    if (allocator && stream) allocator->free(stream);
    allocator.reset();
    if (camera && acquired) camera->release();
    camera.reset();
    cm.reset();
  }
};

Result<std::vector<std::string>> listCameras() {
  std::string err;
  auto cm = sharedManager(&err);
  if (!cm) return makeError(err);
  std::vector<std::string> out;
  for (const auto& c : cm->cameras()) {
    std::string model;
    if (auto m = c->properties().get(lc::properties::Model)) model = " (" + *m + ")";
    out.push_back(c->id() + model);
  }
  return out;
}

LibcameraCapture::LibcameraCapture(LibcameraConfig config) : config_(std::move(config)) {}

LibcameraCapture::~LibcameraCapture() { stop(); }

std::string LibcameraCapture::name() const {
  return "libcamera " + (config_.cameraId.empty() ? std::string("(first camera)") : config_.cameraId) + " [" +
         config_.stream + "]";
}

Status LibcameraCapture::start() {
  if (impl_) return {};
  if (config_.bufferCount < 2 || config_.width <= 0 || config_.height <= 0 || config_.stallTimeout.count() <= 0)
    return makeError(name() + ": invalid configuration (buffers >= 2, positive size and stall timeout)");
  const auto pf = toLibcamera(config_.fourcc);
  if (!pf) return makeError(name() + ": format " + fourccToString(config_.fourcc) + " has no libcamera equivalent");
  auto impl = std::make_shared<Impl>();
  std::string err;
  impl->cm = sharedManager(&err);
  if (!impl->cm) return makeError(err);
  const auto cams = impl->cm->cameras();
  if (cams.empty()) return makeError(name() + ": libcamera sees no camera");
  impl->camera = config_.cameraId.empty() ? cams.front() : impl->cm->get(config_.cameraId);
  if (!impl->camera) {
    std::string ids;
    for (const auto& c : cams) ids += (ids.empty() ? "" : ", ") + c->id();
    return makeError(name() + ": no such camera; libcamera sees: " + ids);
  }
  if (int r = impl->camera->acquire(); r < 0)
    return makeError(name() + ": acquire: " + std::strerror(-r) + " (in use by another process?)");
  impl->acquired = true;
  impl->config = impl->camera->generateConfiguration({lc::StreamRole::VideoRecording});
  if (!impl->config || impl->config->empty()) return makeError(name() + ": no configuration for video recording");
  lc::StreamConfiguration& sc = impl->config->at(0);
  sc.pixelFormat = *pf;
  sc.size = {static_cast<unsigned>(config_.width), static_cast<unsigned>(config_.height)};
  sc.bufferCount = config_.bufferCount;
  if (impl->config->validate() == lc::CameraConfiguration::Invalid)
    return makeError(name() + ": configuration " + sc.toString() + " is invalid for this camera");
  if (sc.pixelFormat != *pf)
    return makeError(name() + ": asked for " + pf->toString() + ", the camera offers " + sc.pixelFormat.toString());
  if (int r = impl->camera->configure(impl->config.get()); r < 0)
    return makeError(name() + ": configure " + sc.toString() + ": " + std::strerror(-r));
  impl->stream = sc.stream();
  impl->allocator = std::make_unique<lc::FrameBufferAllocator>(impl->camera);
  if (int r = impl->allocator->allocate(impl->stream); r < 0)
    return makeError(name() + ": allocate buffers: " + std::strerror(-r));

  // Map every buffer's planes (planes of one buffer often share one dmabuf at different offsets).
  const auto& buffers = impl->allocator->buffers(impl->stream);
  for (const auto& buf : buffers) {
    std::map<int, std::pair<std::uint8_t*, std::size_t>> byFd;
    for (const auto& p : buf->planes()) {
      const int fd = p.fd.get();
      const std::size_t end = std::size_t{p.offset} + p.length;
      auto& e = byFd[fd];
      e.second = std::max(e.second, end);
    }
    for (auto& [fd, e] : byFd) {
      void* m = ::mmap(nullptr, e.second, PROT_READ, MAP_SHARED, fd, 0);
      if (m == MAP_FAILED)
        return makeError(name() + ": mmap of a " + std::to_string(e.second) + "-byte buffer: " + std::strerror(errno));
      impl->unmaps.emplace_back(m, e.second);
      e.first = static_cast<std::uint8_t*>(m);
    }
    auto& planes = impl->maps[buf.get()];
    for (const auto& p : buf->planes()) planes.push_back({byFd[p.fd.get()].first + p.offset, p.length});
    std::unique_ptr<lc::Request> req = impl->camera->createRequest(impl->requests.size());
    if (!req || req->addBuffer(impl->stream, buf.get()) < 0) return makeError(name() + ": cannot build a request");
    impl->requests.push_back(std::move(req));
  }

  // The format as the camera gives it.
  FrameFormat ff;
  ff.width = static_cast<int>(sc.size.width);
  ff.height = static_cast<int>(sc.size.height);
  const std::size_t nplanes = buffers.front()->planes().size();
  if (sc.pixelFormat == lc::formats::NV12) {
    ff.fourcc = nplanes > 1 ? fourcc::kNv12M : fourcc::kNv12;
    if (nplanes > 1)
      ff.planes = {{sc.stride, sc.stride * sc.size.height}, {sc.stride, sc.stride * ((sc.size.height + 1) / 2)}};
    else
      ff.planes = {{sc.stride, sc.frameSize}};
  } else {
    ff.fourcc = config_.fourcc;
    ff.planes = {{isCompressed(ff.fourcc) ? 0u : sc.stride, sc.frameSize}};
  }
  if (Status s = ff.validate(); !s) return makeError(name() + ": " + s.error().message);
  format_ = ff;

  impl->camera->requestCompleted.connect(impl.get(), &Impl::onCompleted);
  impl->camera->disconnected.connect(impl.get(), &Impl::onDisconnected);
  impl_ = impl;
  if (Status s = setControls(config_.controls); !s) {
    impl_.reset();
    return s;
  }
  lc::ControlList initial;
  {
    Lock lock(impl->mutex);
    initial = impl->pending;
    impl->pending.clear();
  }
  if (int r = impl->camera->start(initial.empty() ? nullptr : &initial); r < 0) {
    impl_.reset();
    return makeError(name() + ": start: " + std::strerror(-r));
  }
  {
    Lock lock(impl->mutex);
    impl->running = true;
    for (auto& req : impl->requests)
      if (impl->camera->queueRequest(req.get()) == 0) ++impl->queued;
  }
  return {};
}

void LibcameraCapture::stop() {
  if (impl_) impl_->stopCamera();
  impl_.reset();  // held frames keep the rest alive
}

Status LibcameraCapture::setControls(const ControlSettings& c) {
  if (!impl_) return makeError(name() + ": setControls before start()");
  if (c.whiteBalance_K)
    return makeError(name() + ": libcamera 0.0.3 cannot set a white-balance temperature (only AwbEnable/ColourGains)");
  Lock lock(impl_->mutex);
  if (c.autoExposure) impl_->pending.set(lc::controls::AeEnable, *c.autoExposure);
  if (c.exposure_us) {
    if (*c.exposure_us <= 0) return makeError(name() + ": exposure must be positive");
    impl_->pending.set(lc::controls::ExposureTime, *c.exposure_us);
  }
  if (c.gain) impl_->pending.set(lc::controls::AnalogueGain, static_cast<float>(*c.gain));
  if (c.autoWhiteBalance) impl_->pending.set(lc::controls::AwbEnable, *c.autoWhiteBalance);
  return {};
}

NextFrame LibcameraCapture::next(std::chrono::milliseconds timeout) {
  if (!impl_) return {NextStatus::Failed, {}, name() + ": next() before start()"};
  Impl& im = *impl_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int restarts = 0;
  for (;;) {
    Lock lock(im.mutex);
    const auto stallAt = std::chrono::steady_clock::now() + config_.stallTimeout;
    (void)im.cv.waitUntil(lock, std::min(deadline, stallAt),
                          [&]() FL_REQUIRES(im.mutex) { return !im.completed.empty() || im.disconnected; });
    if (im.disconnected) {
      lock.unlock();
      log_.record({SourceEventKind::Disconnected, monotonicNow(), 1, name() + ": camera disconnected"});
      stop();
      return {NextStatus::Disconnected, {}, name() + ": camera disconnected"};
    }
    if (im.completed.empty()) {
      const bool starved = im.queued == 0;
      lock.unlock();
      if (std::chrono::steady_clock::now() >= deadline) return {NextStatus::Timeout, {}, {}};
      if (starved) continue;  // consumers hold every buffer: back-pressure, not a stall
      log_.record({SourceEventKind::Stall, monotonicNow(), 1,
                   name() + ": no frame for " + std::to_string(config_.stallTimeout.count()) + " ms"});
      if (++restarts > config_.maxRestarts) return {NextStatus::Failed, {}, name() + ": camera stalled"};
      im.stopCamera();
      if (int r = im.camera->start(); r < 0)
        return {NextStatus::Failed, {}, name() + ": restart: " + std::strerror(-r)};
      {
        Lock relock(im.mutex);
        im.running = true;
        for (auto& req : im.requests) {
          req->reuse(lc::Request::ReuseBuffers);
          if (im.camera->queueRequest(req.get()) == 0) ++im.queued;
        }
      }
      log_.record({SourceEventKind::StreamRestarted, monotonicNow(), 1, name() + ": stop/start after a stall"});
      continue;
    }
    lc::Request* r = im.completed.front();
    im.completed.pop_front();
    lock.unlock();
    const lc::FrameBuffer* buf = r->buffers().begin()->second;
    const lc::FrameMetadata& md = buf->metadata();
    std::shared_ptr<Impl> keep = impl_;
    if (md.status != lc::FrameMetadata::FrameSuccess) {
      log_.record({SourceEventKind::CorruptFrame, monotonicNow(), 1,
                   name() + " frame #" + std::to_string(md.sequence) + ": completed with an error"});
      im.requeue(r);
      continue;
    }
    FrameInfo fi;
    fi.stream = config_.stream;
    fi.format = format_;
    fi.sequence = md.sequence;
    const auto ts = r->metadata().get(lc::controls::SensorTimestamp);
    fi.stamp = Timestamp{Duration{ts ? *ts : static_cast<std::int64_t>(md.timestamp)}};
    if (auto v = r->metadata().get(lc::controls::ExposureTime)) fi.controls.exposure_us = *v;
    if (auto v = r->metadata().get(lc::controls::AnalogueGain)) fi.controls.analogueGain = *v;
    if (auto v = r->metadata().get(lc::controls::ColourTemperature)) fi.controls.whiteBalance_K = *v;
    if (auto v = r->metadata().get(lc::controls::AeEnable)) fi.controls.autoExposure = *v;
    if (auto v = r->metadata().get(lc::controls::AwbEnable)) fi.controls.autoWhiteBalance = *v;
    std::vector<FramePlane> planes;
    const auto& maps = im.maps.at(buf);
    const auto mdPlanes = md.planes();
    for (std::size_t p = 0; p < maps.size() && p < format_.planes.size(); ++p) {
      const std::size_t used =
          p < mdPlanes.size() ? std::min<std::size_t>(mdPlanes[p].bytesused, maps[p].length) : maps[p].length;
      planes.push_back(
          {maps[p].base, used, format_.planes[p].stride, buf->planes()[p].fd.get(), buf->planes()[p].offset});
    }
    if (isCompressed(format_.fourcc) &&
        (planes[0].bytesUsed < 4 || planes[0].data[0] != 0xFF || planes[0].data[1] != 0xD8)) {
      log_.record({SourceEventKind::CorruptFrame, fi.stamp, 1, name() + ": MJPEG frame without SOI marker"});
      im.requeue(r);
      continue;
    }
    log_.countFrame();
    return {NextStatus::Frame,
            Frame::make(
                std::move(fi), std::move(planes), [keep, r] { keep->requeue(r); }, keep),
            {}};
  }
}

}  // namespace facelight::drivers::libcam
