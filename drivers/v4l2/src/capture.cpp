#include "facelight/drivers/v4l2/capture.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "facelight/core/checked.hpp"
#include "facelight/core/sync.hpp"

namespace facelight::drivers::v4l2 {

namespace {

std::string err(int negErrno) { return std::strerror(-negErrno); }

int xioctl(V4l2Io& io, int fd, unsigned long req, void* arg) {
  int r;
  do {
    r = io.ioctl(fd, req, arg);
  } while (r == -EINTR);
  return r;
}

struct Mapping {
  void* addr = nullptr;
  std::size_t length = 0;
  int dmabuf = -1;
};

enum class BufState : std::uint8_t { Free, Queued, Held };

Timestamp toStamp(const timeval& tv) {
  // Saturating: the kernel's seconds are not ours to trust (a fake device replays a file's stamps).
  return Timestamp{Duration{checked::addSat(checked::mulSat(std::int64_t{tv.tv_sec}, 1'000'000'000),
                                            checked::mulSat(std::int64_t{tv.tv_usec}, 1000))}};
}

}  // namespace

bool looksLikeWholeJpeg(const std::uint8_t* data, std::size_t size) {
  if (data == nullptr || size < 4 || data[0] != 0xFF || data[1] != 0xD8) return false;
  std::size_t end = size;
  // Some UVC cameras pad after EOI with zeros; look back over at most 4 KiB of padding.
  const std::size_t limit = size > 4096 ? size - 4096 : 2;
  while (end > limit && data[end - 1] == 0) --end;
  return end >= 4 && data[end - 2] == 0xFF && data[end - 1] == 0xD9;
}

/// The device descriptor, its mapped buffers and their states. Shared by the capture and every frame it hands
/// out, so a frame may outlive stop() (its buffer then is not re-queued); the last owner unmaps and closes.
struct V4l2Capture::BufferSet {
  std::shared_ptr<V4l2Io> io;
  int fd = -1;
  std::string device;
  std::uint32_t type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  std::size_t planes = 1;
  std::vector<std::vector<Mapping>> maps;  // [buffer][plane]
  mutable Mutex mutex;
  std::vector<BufState> state FL_GUARDED_BY(mutex);
  bool streaming FL_GUARDED_BY(mutex) = false;
  bool dead FL_GUARDED_BY(mutex) = false;  ///< ENODEV seen

  bool multiplanar() const { return type == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE; }

  /// QBUF; the caller holds `mutex`.
  int queueLocked(std::uint32_t index) FL_REQUIRES(mutex) {
    v4l2_buffer b{};
    v4l2_plane pl[VIDEO_MAX_PLANES]{};
    b.type = type;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    if (multiplanar()) {
      b.m.planes = pl;
      b.length = static_cast<std::uint32_t>(planes);
    }
    const int r = xioctl(*io, fd, VIDIOC_QBUF, &b);
    if (r == 0)
      state[index] = BufState::Queued;
    else if (r == -ENODEV)
      dead = true;
    return r;
  }

  void release(std::uint32_t index) {
    Lock lock(mutex);
    state[index] = BufState::Free;
    if (streaming && !dead) (void)queueLocked(index);
  }

  ~BufferSet() {
    for (auto& b : maps)
      for (Mapping& m : b) {
        if (m.dmabuf >= 0) ::close(m.dmabuf);  // dmabufs are real descriptors, fake device or not
        if (m.addr != nullptr) io->munmap(m.addr, m.length);
      }
    if (fd >= 0) io->close(fd);
  }
};

Status validate(const V4l2Config& c) {
  if (c.device.empty()) return makeError("v4l2 config: no device path");
  if (c.width <= 0 || c.height <= 0 || c.width > 16384 || c.height > 16384)
    return makeError("v4l2 config " + c.device + ": size " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                     " out of range");
  if (c.bufferCount < 2 || c.bufferCount > VIDEO_MAX_FRAME)
    return makeError("v4l2 config " + c.device + ": buffer count " + std::to_string(c.bufferCount) + " not in 2.." +
                     std::to_string(VIDEO_MAX_FRAME));
  if (c.stallTimeout.count() <= 0) return makeError("v4l2 config " + c.device + ": stall timeout must be positive");
  if (c.fps > 1000) return makeError("v4l2 config " + c.device + ": fps " + std::to_string(c.fps) + " > 1000");
  return {};
}

V4l2Capture::V4l2Capture(std::shared_ptr<V4l2Io> io, V4l2Config config)
    : io_(std::move(io)), config_(std::move(config)) {}

V4l2Capture::~V4l2Capture() { stop(); }

std::size_t V4l2Capture::queuedBuffers() const {
  if (!set_) return 0;
  Lock lock(set_->mutex);
  return static_cast<std::size_t>(std::count(set_->state.begin(), set_->state.end(), BufState::Queued));
}

Status V4l2Capture::start() {
  if (Status s = validate(config_); !s) return s;
  if (state_ == State::Streaming) return {};
  if (Status s = open(); !s) {
    state_ = State::Stopped;
    return s;
  }
  state_ = State::Streaming;
  return {};
}

void V4l2Capture::stop() {
  close();
  state_ = State::Stopped;
}

void V4l2Capture::close() {
  if (!set_) return;
  {
    Lock lock(set_->mutex);
    if (set_->streaming && !set_->dead) {
      std::uint32_t t = set_->type;
      (void)xioctl(*io_, set_->fd, VIDIOC_STREAMOFF, &t);
    }
    set_->streaming = false;
  }
  set_.reset();  // frames still held keep the mappings alive until they go
}

Status V4l2Capture::open() {
  const std::string& dev = config_.device;
  auto set = std::make_shared<BufferSet>();
  set->io = io_;
  set->device = dev;
  set->fd = io_->open(dev, O_RDWR | O_NONBLOCK);
  if (set->fd < 0) return makeError(dev + ": open: " + err(set->fd));

  v4l2_capability cap{};
  if (int r = xioctl(*io_, set->fd, VIDIOC_QUERYCAP, &cap); r < 0)
    return makeError(dev + ": VIDIOC_QUERYCAP: " + err(r) + " (not a V4L2 device?)");
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info_ = {};
  info_.driver = reinterpret_cast<const char*>(cap.driver);
  info_.card = reinterpret_cast<const char*>(cap.card);
  info_.busInfo = reinterpret_cast<const char*>(cap.bus_info);
  if (!(caps & V4L2_CAP_STREAMING)) return makeError(dev + " (" + info_.card + "): no streaming I/O");
  if (caps & V4L2_CAP_VIDEO_CAPTURE) {
    set->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  } else if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) {
    set->type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
  } else {
    return makeError(dev + " (" + info_.card + "): not a video capture device");
  }
  info_.multiplanar = set->multiplanar();

  // Format negotiation: the requested fourcc must be offered (NV12 and NM12 stand in for each other).
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = set->type;
    if (xioctl(*io_, set->fd, VIDIOC_ENUM_FMT, &d) < 0) break;
    info_.formats.push_back(d.pixelformat);
  }
  std::uint32_t want = config_.fourcc;
  auto offered = [&](std::uint32_t f) {
    return std::find(info_.formats.begin(), info_.formats.end(), f) != info_.formats.end();
  };
  if (!offered(want) && want == fourcc::kNv12 && offered(fourcc::kNv12M)) want = fourcc::kNv12M;
  if (!offered(want) && want == fourcc::kNv12M && offered(fourcc::kNv12)) want = fourcc::kNv12;
  if (!offered(want)) {
    std::string list;
    for (std::uint32_t f : info_.formats) list += (list.empty() ? "" : ", ") + fourccToString(f);
    return makeError(dev + " (" + info_.card + "): format " + fourccToString(config_.fourcc) +
                     " not offered; the device offers: " + (list.empty() ? "none" : list));
  }
  v4l2_format fmt{};
  fmt.type = set->type;
  if (set->multiplanar()) {
    fmt.fmt.pix_mp.pixelformat = want;
    fmt.fmt.pix_mp.width = static_cast<std::uint32_t>(config_.width);
    fmt.fmt.pix_mp.height = static_cast<std::uint32_t>(config_.height);
    fmt.fmt.pix_mp.field = V4L2_FIELD_NONE;
  } else {
    fmt.fmt.pix.pixelformat = want;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(config_.width);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(config_.height);
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
  }
  if (int r = xioctl(*io_, set->fd, VIDIOC_S_FMT, &fmt); r < 0)
    return makeError(dev + ": VIDIOC_S_FMT " + fourccToString(want) + " " + std::to_string(config_.width) + "x" +
                     std::to_string(config_.height) + ": " + err(r));
  FrameFormat ff;
  if (set->multiplanar()) {
    const auto& mp = fmt.fmt.pix_mp;
    ff.fourcc = mp.pixelformat;
    ff.width = static_cast<int>(mp.width);
    ff.height = static_cast<int>(mp.height);
    if (mp.num_planes == 0 || mp.num_planes > 3)
      return makeError(dev + ": driver reports " + std::to_string(mp.num_planes) + " planes");
    for (std::uint8_t p = 0; p < mp.num_planes; ++p)
      ff.planes.push_back({mp.plane_fmt[p].bytesperline, mp.plane_fmt[p].sizeimage});
  } else {
    const auto& sp = fmt.fmt.pix;
    ff.fourcc = sp.pixelformat;
    ff.width = static_cast<int>(sp.width);
    ff.height = static_cast<int>(sp.height);
    ff.planes.push_back({sp.bytesperline, sp.sizeimage});
  }
  if (ff.fourcc != want)
    return makeError(dev + ": asked for " + fourccToString(want) + ", the driver chose " + fourccToString(ff.fourcc));
  if (Status s = ff.validate(); !s) return makeError(dev + ": driver's format is unusable: " + s.error().message);
  set->planes = ff.planes.size();

  // Frame interval.
  v4l2_streamparm parm{};
  parm.type = set->type;
  if (xioctl(*io_, set->fd, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) &&
      config_.fps > 0) {
    parm.parm.capture.timeperframe = {1, config_.fps};
    if (int r = xioctl(*io_, set->fd, VIDIOC_S_PARM, &parm); r < 0)
      return makeError(dev + ": VIDIOC_S_PARM " + std::to_string(config_.fps) + " fps: " + err(r));
  }
  info_.frameIntervalNum = parm.parm.capture.timeperframe.numerator;
  info_.frameIntervalDen = parm.parm.capture.timeperframe.denominator;

  // Buffers.
  v4l2_requestbuffers req{};
  req.count = config_.bufferCount;
  req.type = set->type;
  req.memory = V4L2_MEMORY_MMAP;
  if (int r = xioctl(*io_, set->fd, VIDIOC_REQBUFS, &req); r < 0)
    return makeError(dev + ": VIDIOC_REQBUFS " + std::to_string(config_.bufferCount) + " mmap buffers: " + err(r));
  if (req.count < 2) return makeError(dev + ": driver granted only " + std::to_string(req.count) + " buffers");
  set->maps.resize(req.count);
  {
    Lock lock(set->mutex);  // not shared yet; taken so the state is only ever touched under it
    set->state.assign(req.count, BufState::Free);
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    v4l2_plane pl[VIDEO_MAX_PLANES]{};
    b.type = set->type;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (set->multiplanar()) {
      b.m.planes = pl;
      b.length = static_cast<std::uint32_t>(set->planes);
    }
    if (int r = xioctl(*io_, set->fd, VIDIOC_QUERYBUF, &b); r < 0)
      return makeError(dev + ": VIDIOC_QUERYBUF " + std::to_string(i) + ": " + err(r));
    for (std::size_t p = 0; p < set->planes; ++p) {
      const std::size_t len = set->multiplanar() ? pl[p].length : b.length;
      const off_t off = set->multiplanar() ? static_cast<off_t>(pl[p].m.mem_offset) : static_cast<off_t>(b.m.offset);
      int e = 0;
      void* addr = io_->mmap(len, PROT_READ | PROT_WRITE, MAP_SHARED, set->fd, off, &e);
      if (addr == nullptr)
        return makeError(dev + ": mmap of buffer " + std::to_string(i) + " plane " + std::to_string(p) + " (" +
                         std::to_string(len) + " bytes): " + std::strerror(e));
      Mapping m{addr, len, -1};
      if (config_.exportDmabuf) {
        v4l2_exportbuffer x{};
        x.type = set->type;
        x.index = i;
        x.plane = static_cast<std::uint32_t>(p);
        x.flags = O_CLOEXEC | O_RDONLY;
        if (int r = xioctl(*io_, set->fd, VIDIOC_EXPBUF, &x); r < 0) {
          io_->munmap(addr, len);
          return makeError(dev + ": VIDIOC_EXPBUF buffer " + std::to_string(i) + " plane " + std::to_string(p) + ": " +
                           err(r));
        }
        m.dmabuf = x.fd;
      }
      set->maps[i].push_back(m);
    }
  }

  {
    Lock lock(set->mutex);
    for (std::uint32_t i = 0; i < req.count; ++i)
      if (int r = set->queueLocked(i); r < 0)
        return makeError(dev + ": VIDIOC_QBUF " + std::to_string(i) + ": " + err(r));
    std::uint32_t t = set->type;
    if (int r = xioctl(*io_, set->fd, VIDIOC_STREAMON, &t); r < 0)
      return makeError(dev + ": VIDIOC_STREAMON: " + err(r));
    set->streaming = true;
  }
  format_ = ff;
  set_ = std::move(set);
  tracker_.reset();
  lastFrame_ = std::chrono::steady_clock::now();
  restartsInARow_ = 0;
  poolExhaustedReported_ = false;
  if (Status s = setControls(config_.controls); !s) {
    close();
    return s;
  }
  return {};
}

Status V4l2Capture::restartStream() {
  BufferSet& s = *set_;
  Lock lock(s.mutex);
  std::uint32_t t = s.type;
  if (int r = xioctl(*io_, s.fd, VIDIOC_STREAMOFF, &t); r < 0)
    return makeError(config_.device + ": VIDIOC_STREAMOFF: " + err(r));
  s.streaming = false;
  for (BufState& b : s.state)
    if (b == BufState::Queued) b = BufState::Free;  // STREAMOFF returns every queued buffer to us
  for (std::uint32_t i = 0; i < s.state.size(); ++i)
    if (s.state[i] == BufState::Free)
      if (int r = s.queueLocked(i); r < 0)
        return makeError(config_.device + ": VIDIOC_QBUF " + std::to_string(i) + ": " + err(r));
  if (int r = xioctl(*io_, s.fd, VIDIOC_STREAMON, &t); r < 0)
    return makeError(config_.device + ": VIDIOC_STREAMON: " + err(r));
  s.streaming = true;
  return {};
}

void V4l2Capture::markDisconnected(const std::string& why) {
  log_.record({SourceEventKind::Disconnected, monotonicNow(), 1, config_.device + ": " + why});
  if (set_) {
    Lock lock(set_->mutex);
    set_->dead = true;
    set_->streaming = false;
  }
  set_.reset();
  state_ = State::Disconnected;
  lastReconnectTry_ = std::chrono::steady_clock::now();
}

Status V4l2Capture::setControls(const ControlSettings& c) {
  if (!set_) return makeError(name() + ": setControls while not streaming");
  auto set = [&](std::uint32_t id, std::int32_t value, const char* what) -> Status {
    v4l2_control ctrl{id, value};
    if (int r = xioctl(*io_, set_->fd, VIDIOC_S_CTRL, &ctrl); r < 0)
      return makeError(config_.device + ": set " + what + " = " + std::to_string(value) + ": " + err(r));
    return {};
  };
  if (c.autoExposure) {
    if (*c.autoExposure) {
      // Cameras offer different auto modes: full auto first, then aperture priority (UVC).
      v4l2_control ctrl{V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_AUTO};
      if (xioctl(*io_, set_->fd, VIDIOC_S_CTRL, &ctrl) < 0)
        if (Status s = set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY, "auto exposure"); !s) return s;
    } else if (Status s = set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure"); !s) {
      return s;
    }
  }
  if (c.exposure_us) {
    if (*c.exposure_us <= 0)
      return makeError(config_.device + ": exposure " + std::to_string(*c.exposure_us) + " us is not positive");
    // V4L2_CID_EXPOSURE_ABSOLUTE counts 100 us units.
    if (Status s = set(V4L2_CID_EXPOSURE_ABSOLUTE, std::max(1, (*c.exposure_us + 50) / 100), "exposure (100 us units)");
        !s)
      return s;
  }
  if (c.gain) {
    v4l2_control ctrl{V4L2_CID_GAIN, *c.gain};
    if (xioctl(*io_, set_->fd, VIDIOC_S_CTRL, &ctrl) < 0)
      if (Status s = set(V4L2_CID_ANALOGUE_GAIN, *c.gain, "analogue gain"); !s) return s;
  }
  if (c.autoWhiteBalance)
    if (Status s = set(V4L2_CID_AUTO_WHITE_BALANCE, *c.autoWhiteBalance ? 1 : 0, "auto white balance"); !s) return s;
  if (c.whiteBalance_K)
    if (Status s = set(V4L2_CID_WHITE_BALANCE_TEMPERATURE, *c.whiteBalance_K, "white balance (K)"); !s) return s;
  return {};
}

NextFrame V4l2Capture::next(std::chrono::milliseconds timeout) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + timeout;
  if (state_ == State::Stopped) return {NextStatus::Failed, {}, name() + ": next() before start()"};
  if (state_ == State::Failed) return {NextStatus::Failed, {}, failure_};
  for (;;) {
    if (state_ == State::Disconnected) {
      const auto now = Clock::now();
      if (now - lastReconnectTry_ < config_.reconnectInterval) {
        return {NextStatus::Disconnected, {}, name() + ": device disconnected; retrying"};
      }
      lastReconnectTry_ = now;
      if (Status s = open(); !s)
        return {NextStatus::Disconnected, {}, name() + ": reconnect failed: " + s.error().message};
      state_ = State::Streaming;
      log_.record({SourceEventKind::Reconnected, monotonicNow(), 1, name() + ": streaming again"});
    }
    const auto now = Clock::now();
    const auto stallAt = lastFrame_ + config_.stallTimeout;
    const auto until = std::min(deadline, stallAt);
    const int waitMs = static_cast<int>(
        std::max<std::int64_t>(0, std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count()));
    pollfd pfd{set_->fd, POLLIN, 0};
    const int r = io_->poll(&pfd, 1, waitMs);
    if (r == -EINTR) continue;
    if (r < 0) {
      markDisconnected("poll: " + err(r));
      return {NextStatus::Disconnected, {}, name() + ": poll: " + err(r)};
    }
    if (r > 0 && (pfd.revents & (POLLIN | POLLERR | POLLHUP | POLLNVAL))) {
      NextFrame f = dequeue();
      if (f.status == NextStatus::Frame || f.status == NextStatus::Disconnected || f.status == NextStatus::Failed)
        return f;
      if (Clock::now() >= deadline) return {NextStatus::Timeout, {}, {}};
      continue;  // a corrupt frame was skipped, or EAGAIN
    }
    // Nothing ready.
    const auto t = Clock::now();
    if (queuedBuffers() == 0) {
      // Every buffer is held by consumers: back-pressure, not a stall.
      if (!poolExhaustedReported_) {
        poolExhaustedReported_ = true;
        log_.record({SourceEventKind::PoolExhausted, monotonicNow(), 1,
                     name() + ": all " + std::to_string(config_.bufferCount) + " buffers are held by consumers"});
      }
      lastFrame_ = t;
      if (t >= deadline) return {NextStatus::Timeout, {}, {}};
      continue;
    }
    if (t >= stallAt) {
      log_.record({SourceEventKind::Stall, monotonicNow(), 1,
                   name() + ": no frame for " + std::to_string(config_.stallTimeout.count()) + " ms"});
      if (++restartsInARow_ > config_.maxRestarts) {
        failure_ =
            name() + ": device stalled: no frame after " + std::to_string(config_.maxRestarts) + " stream restarts";
        close();
        state_ = State::Failed;
        return {NextStatus::Failed, {}, failure_};
      }
      if (Status s = restartStream(); !s) {
        markDisconnected(s.error().message);
        return {NextStatus::Disconnected, {}, s.error().message};
      }
      log_.record({SourceEventKind::StreamRestarted, monotonicNow(), 1, name() + ": STREAMOFF/STREAMON after a stall"});
      lastFrame_ = Clock::now();
      continue;
    }
    if (t >= deadline) return {NextStatus::Timeout, {}, {}};
  }
}

NextFrame V4l2Capture::dequeue() {
  BufferSet& s = *set_;
  v4l2_buffer b{};
  v4l2_plane pl[VIDEO_MAX_PLANES]{};
  b.type = s.type;
  b.memory = V4L2_MEMORY_MMAP;
  if (s.multiplanar()) {
    b.m.planes = pl;
    b.length = static_cast<std::uint32_t>(s.planes);
  }
  int r;
  {
    Lock lock(s.mutex);
    r = xioctl(*io_, s.fd, VIDIOC_DQBUF, &b);
    if (r == 0 && b.index < s.state.size()) s.state[b.index] = BufState::Held;
  }
  if (r == -EAGAIN) return {NextStatus::Timeout, {}, {}};
  if (r == -ENODEV || r == -EPIPE || r == -EIO) {
    markDisconnected("VIDIOC_DQBUF: " + err(r));
    return {NextStatus::Disconnected, {}, name() + ": VIDIOC_DQBUF: " + err(r)};
  }
  if (r == -EINVAL) {
    // POLLERR with EINVAL: the queue is not streaming (the driver stopped it). Restart, as after a stall.
    if (Status st = restartStream(); !st) {
      markDisconnected(st.error().message);
      return {NextStatus::Disconnected, {}, st.error().message};
    }
    log_.record({SourceEventKind::StreamRestarted, monotonicNow(), 1, name() + ": the driver stopped the queue"});
    return {NextStatus::Timeout, {}, {}};
  }
  if (r < 0) {
    failure_ = name() + ": VIDIOC_DQBUF: " + err(r);
    close();
    state_ = State::Failed;
    return {NextStatus::Failed, {}, failure_};
  }
  if (b.index >= s.maps.size()) {
    failure_ =
        name() + ": driver returned buffer index " + std::to_string(b.index) + " of " + std::to_string(s.maps.size());
    close();
    state_ = State::Failed;
    return {NextStatus::Failed, {}, failure_};
  }
  poolExhaustedReported_ = false;
  lastFrame_ = std::chrono::steady_clock::now();
  restartsInARow_ = 0;
  const std::uint32_t index = b.index;
  const Timestamp stamp = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
                              ? toStamp(b.timestamp)
                              : monotonicNow();

  std::vector<FramePlane> planes;
  for (std::size_t p = 0; p < s.planes; ++p) {
    const Mapping& m = s.maps[index][p];
    // Multi-planar bytesused counts the data_offset bytes before the payload.
    const std::size_t used = s.multiplanar() ? pl[p].bytesused : b.bytesused;
    const std::size_t off = s.multiplanar() ? std::min<std::size_t>(pl[p].data_offset, m.length) : 0;
    const std::size_t payload = std::min(used > off ? used - off : 0, m.length - off);
    planes.push_back(
        {static_cast<const std::uint8_t*>(m.addr) + off, payload, format_.planes[p].stride, m.dmabuf, off});
  }
  // Corrupt frames: flagged by the driver, too short for their rows, or JPEG without its markers.
  std::string corrupt;
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    corrupt = "the driver flagged the buffer (V4L2_BUF_FLAG_ERROR)";
  } else if (isCompressed(format_.fourcc)) {
    if (config_.checkMjpeg && !looksLikeWholeJpeg(planes[0].data, planes[0].bytesUsed))
      corrupt = "MJPEG frame of " + std::to_string(planes[0].bytesUsed) + " bytes lacks its SOI/EOI markers";
  } else {
    const auto geo = planeGeometry(format_.fourcc, format_.width, format_.height);
    for (std::size_t p = 0; p < geo.size() && p < planes.size(); ++p) {
      const std::uint64_t need = std::uint64_t{format_.planes[p].stride} * (geo[p].rows - 1) + geo[p].rowBytes;
      if (planes[p].bytesUsed < need) {
        corrupt = "short frame: plane " + std::to_string(p) + " has " + std::to_string(planes[p].bytesUsed) +
                  " bytes, needs " + std::to_string(need);
        break;
      }
    }
  }
  tracker_.observe(b.sequence, stamp, name(), log_);
  if (!corrupt.empty()) {
    log_.record(
        {SourceEventKind::CorruptFrame, stamp, 1, name() + " frame #" + std::to_string(b.sequence) + ": " + corrupt});
    s.release(index);
    return {NextStatus::Timeout, {}, {}};
  }

  FrameInfo fi;
  fi.stream = config_.stream;
  fi.format = format_;
  fi.stamp = stamp;
  fi.sequence = b.sequence;
  fi.flags = 0;
  // Controls in force, read with every frame (one VIDIOC_G_EXT_CTRLS).
  {
    v4l2_ext_control c[5]{};
    c[0].id = V4L2_CID_EXPOSURE_ABSOLUTE;
    c[1].id = V4L2_CID_GAIN;
    c[2].id = V4L2_CID_WHITE_BALANCE_TEMPERATURE;
    c[3].id = V4L2_CID_EXPOSURE_AUTO;
    c[4].id = V4L2_CID_AUTO_WHITE_BALANCE;
    v4l2_ext_controls cs{};
    cs.which = V4L2_CTRL_WHICH_CUR_VAL;
    cs.count = 5;
    cs.controls = c;
    if (xioctl(*io_, s.fd, VIDIOC_G_EXT_CTRLS, &cs) == 0) {
      fi.controls.exposure_us = std::int32_t{c[0].value} * 100;
      fi.controls.analogueGain = static_cast<double>(std::int32_t{c[1].value});
      fi.controls.whiteBalance_K = std::int32_t{c[2].value};
      fi.controls.autoExposure = c[3].value != V4L2_EXPOSURE_MANUAL;
      fi.controls.autoWhiteBalance = c[4].value != 0;
    } else {
      // Not every camera has every control: read the ones it has, one by one.
      auto get = [&](std::uint32_t id) -> std::optional<std::int32_t> {
        v4l2_control one{id, 0};
        if (xioctl(*io_, s.fd, VIDIOC_G_CTRL, &one) < 0) return std::nullopt;
        return one.value;
      };
      if (auto v = get(V4L2_CID_EXPOSURE_ABSOLUTE)) fi.controls.exposure_us = *v * 100;
      if (auto v = get(V4L2_CID_GAIN))
        fi.controls.analogueGain = *v;
      else if (auto g = get(V4L2_CID_ANALOGUE_GAIN))
        fi.controls.analogueGain = *g;
      if (auto v = get(V4L2_CID_WHITE_BALANCE_TEMPERATURE)) fi.controls.whiteBalance_K = *v;
      if (auto v = get(V4L2_CID_EXPOSURE_AUTO)) fi.controls.autoExposure = *v != V4L2_EXPOSURE_MANUAL;
      if (auto v = get(V4L2_CID_AUTO_WHITE_BALANCE)) fi.controls.autoWhiteBalance = *v != 0;
    }
  }
  log_.countFrame();
  if (config_.copyFrames) {
    auto copy = std::make_shared<std::vector<std::vector<std::uint8_t>>>();
    for (FramePlane& p : planes) {
      copy->emplace_back(p.data, p.data + p.bytesUsed);
      p.data = copy->back().data();
      p.dmabufFd = -1;
    }
    s.release(index);
    return {NextStatus::Frame, Frame::make(std::move(fi), std::move(planes), nullptr, copy), {}};
  }
  std::shared_ptr<BufferSet> keep = set_;
  return {NextStatus::Frame,
          Frame::make(
              std::move(fi), std::move(planes), [keep, index] { keep->release(index); }, keep),
          {}};
}

}  // namespace facelight::drivers::v4l2
