#include "facelight/drivers/v4l2/fake_device.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <type_traits>

#include "facelight/core/checked.hpp"
#include "facelight/core/sync.hpp"

namespace facelight::drivers::v4l2 {

namespace {
constexpr std::size_t kPage = 4096;
std::size_t pageRound(std::size_t n) { return (n + kPage - 1) / kPage * kPage; }

struct Control {
  std::uint32_t type;
  std::int32_t min, max, step, def, value;
  const char* name;
};
}  // namespace

struct FakeV4l2Io::Impl {
  struct Plane {
    int memfd = -1;
    std::uint8_t* ptr = nullptr;  // the "device's" own mapping
    std::size_t length = 0;
    std::uint32_t bytesUsed = 0;
    int mapped = 0;
  };
  enum class St : std::uint8_t { Dequeued, Queued, Done };
  struct Buf {
    std::vector<Plane> planes;
    St st = St::Dequeued;
    timeval stamp{};
    std::uint32_t sequence = 0;
    std::uint32_t flags = 0;
  };
  struct Handle {
    int generation = 0;
    bool nonblock = false;
  };
  struct Map {
    std::size_t buf, plane, length;
    int memfd;  // kept open while mapped, so a freed buffer's pages stay valid like the kernel's
  };

  FakeV4l2Io& self;
  FakeDeviceConfig cfg;
  std::uint32_t type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  mutable Mutex m;
  CondVar cv;
  std::map<int, Handle> fds FL_GUARDED_BY(m);
  int nextFd FL_GUARDED_BY(m) = 1000;
  int generation FL_GUARDED_BY(m) = 0;
  bool present FL_GUARDED_BY(m) = true;
  int owner FL_GUARDED_BY(m) = -1;
  std::vector<Buf> bufs FL_GUARDED_BY(m);
  bool streaming FL_GUARDED_BY(m) = false;
  std::deque<std::uint32_t> queued FL_GUARDED_BY(m);
  std::deque<std::uint32_t> done FL_GUARDED_BY(m);
  std::map<void*, Map> maps FL_GUARDED_BY(m);
  std::size_t feedPos FL_GUARDED_BY(m) = 0;  // absolute index of the next feed frame (counts over loops)
  bool stallCleared FL_GUARDED_BY(m) = false;
  bool unplugFired FL_GUARDED_BY(m) = false;
  std::chrono::steady_clock::time_point paceWall FL_GUARDED_BY(m) = {};
  Timestamp paceStamp FL_GUARDED_BY(m) = {};
  Timestamp lastDelivered FL_GUARDED_BY(m) = {};
  const FeedFrame* lastFrame FL_GUARDED_BY(m) = nullptr;
  Duration interval FL_GUARDED_BY(m) = Duration{33'333'333};
  std::map<std::uint32_t, Control> ctrls FL_GUARDED_BY(m);
  FakeDeviceStats stats FL_GUARDED_BY(m);

  Impl(FakeV4l2Io& s, FakeDeviceConfig c) : self(s), cfg(std::move(c)) {
    type = cfg.multiplanar ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
    // Like a UVC camera: the exposure menu offers manual (1) and aperture priority (3).
    ctrls[V4L2_CID_EXPOSURE_AUTO] = {V4L2_CTRL_TYPE_MENU, 0, 3, 1, 3, 3, "Auto Exposure"};
    ctrls[V4L2_CID_EXPOSURE_ABSOLUTE] = {V4L2_CTRL_TYPE_INTEGER, 1, 10000, 1, 100, 100, "Exposure Time, Absolute"};
    ctrls[V4L2_CID_GAIN] = {V4L2_CTRL_TYPE_INTEGER, 0, 255, 1, 16, 16, "Gain"};
    ctrls[V4L2_CID_AUTO_WHITE_BALANCE] = {V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1, 1, 1, "White Balance, Auto"};
    ctrls[V4L2_CID_WHITE_BALANCE_TEMPERATURE] = {V4L2_CTRL_TYPE_INTEGER,     2800, 6500, 10, 4600, 4600,
                                                 "White Balance Temperature"};
  }

  int reject(unsigned long req, int e, const std::string& why) FL_REQUIRES(m) {
    stats.rejected.push_back(ioctlName(req) + ": " + strerrorname(e) + " (" + why + ")");
    return -e;
  }
  static std::string strerrorname(int e) {
    switch (e) {
      case EINVAL: return "EINVAL";
      case EBUSY: return "EBUSY";
      case EAGAIN: return "EAGAIN";
      case ENODEV: return "ENODEV";
      case ENOTTY: return "ENOTTY";
      case EBADF: return "EBADF";
      case EIO: return "EIO";
      default: return std::to_string(e);
    }
  }
  std::size_t nplanes() const { return self.format_.planes.size(); }
  bool mp() const { return cfg.multiplanar; }

  void freeBuffers() FL_REQUIRES(m) {
    for (Buf& b : bufs)
      for (Plane& p : b.planes) {
        if (p.ptr) ::munmap(p.ptr, p.length);
        if (p.memfd >= 0 && p.mapped == 0) ::close(p.memfd);
        // a still-mapped plane's memfd is closed by the last munmap (Map::memfd)
      }
    bufs.clear();
    queued.clear();
    done.clear();
    streaming = false;
    owner = -1;
  }

  // Feed frame for absolute index `abs`, with the loop's stamp/sequence offsets (saturating: the stamps are a
  // recording's, the lap count grows without bound).
  const FeedFrame& feedAt(std::size_t abs, Timestamp* stamp, std::uint32_t* seq) const FL_REQUIRES(m) {
    const auto& f = self.feed_;
    const std::size_t n = f.size();
    const std::size_t lap = abs / n, k = abs % n;
    const Duration span = checked::plusSat(checked::diffSat(f.back().info.stamp, f.front().info.stamp), interval);
    const std::uint32_t seqSpan = f.back().info.sequence - f.front().info.sequence + 1;
    *stamp = checked::plusSat(f[k].info.stamp, checked::timesSat(span, static_cast<std::int64_t>(lap)));
    *seq = f[k].info.sequence + seqSpan * static_cast<std::uint32_t>(lap);
    return f[k];
  }

  void doUnplug() FL_REQUIRES(m) {
    present = false;
    ++generation;
    freeBuffers();
    cv.notifyAll();
  }

  /// Fills the oldest queued buffer with the next due feed frame. Returns the wall time it is due if not yet.
  std::optional<std::chrono::steady_clock::time_point> produce() FL_REQUIRES(m) {
    const auto& f = self.feed_;
    while (streaming && present && !queued.empty()) {
      if (!cfg.loop && feedPos >= f.size()) return std::nullopt;
      if (cfg.faults.unplugBefore && feedPos == *cfg.faults.unplugBefore && !unplugFired) {
        unplugFired = true;
        doUnplug();
        return std::nullopt;
      }
      if (cfg.faults.stallBefore && feedPos >= *cfg.faults.stallBefore && !stallCleared) return std::nullopt;
      Timestamp stamp;
      std::uint32_t seq = 0;
      const FeedFrame& fr = feedAt(feedPos, &stamp, &seq);
      if (cfg.faults.drop.count(feedPos)) {
        ++feedPos;
        continue;
      }
      if (cfg.paced) {
        static_assert(std::is_same_v<std::chrono::steady_clock::duration, Duration>);
        const auto due = std::chrono::steady_clock::time_point{
            checked::plusSat(paceWall.time_since_epoch(), checked::diffSat(stamp, paceStamp))};
        if (std::chrono::steady_clock::now() < due) return due;
      }
      const std::uint32_t idx = queued.front();
      queued.pop_front();
      Buf& b = bufs[idx];
      for (std::size_t p = 0; p < b.planes.size(); ++p) {
        const auto& src = fr.planes[p];
        const std::size_t n = std::min(src.size(), b.planes[p].length);
        std::memcpy(b.planes[p].ptr, src.data(), n);
        b.planes[p].bytesUsed = static_cast<std::uint32_t>(n);
      }
      b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
      if (cfg.faults.corrupt.count(feedPos)) {
        if (isCompressed(self.format_.fourcc)) {
          b.planes[0].ptr[0] = 0x00;  // SOI marker gone
        } else {
          b.flags |= V4L2_BUF_FLAG_ERROR;
        }
      }
      if (cfg.faults.reorder.count(feedPos) && stats.delivered > 0)
        stamp = checked::plusSat(lastDelivered, Duration{-1'000'000});
      b.stamp.tv_sec = static_cast<time_t>(stamp.sinceEpoch.count() / 1'000'000'000);
      b.stamp.tv_usec = static_cast<suseconds_t>((stamp.sinceEpoch.count() % 1'000'000'000) / 1000);
      b.sequence = seq;
      b.st = St::Done;
      done.push_back(idx);
      lastDelivered = stamp;
      lastFrame = &fr;
      ++feedPos;
      ++stats.delivered;
      return std::nullopt;
    }
    return std::nullopt;
  }

  int checkHandle(int fd, Handle** h) FL_REQUIRES(m) {
    auto it = fds.find(fd);
    if (it == fds.end()) return -EBADF;
    if (!present || it->second.generation != generation) return -ENODEV;
    *h = &it->second;
    return 0;
  }

  void fillFormat(v4l2_format& f) const FL_REQUIRES(m) {
    const FrameFormat& ff = self.format_;
    if (mp()) {
      auto& p = f.fmt.pix_mp;
      std::memset(&p, 0, sizeof p);
      p.width = static_cast<std::uint32_t>(ff.width);
      p.height = static_cast<std::uint32_t>(ff.height);
      p.pixelformat = ff.fourcc;
      p.field = V4L2_FIELD_NONE;
      p.colorspace = isCompressed(ff.fourcc) ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
      p.num_planes = static_cast<std::uint8_t>(ff.planes.size());
      for (std::size_t i = 0; i < ff.planes.size(); ++i) {
        p.plane_fmt[i].bytesperline = ff.planes[i].stride;
        p.plane_fmt[i].sizeimage = ff.planes[i].size;
      }
    } else {
      auto& p = f.fmt.pix;
      std::memset(&p, 0, sizeof p);
      p.width = static_cast<std::uint32_t>(ff.width);
      p.height = static_cast<std::uint32_t>(ff.height);
      p.pixelformat = ff.fourcc;
      p.field = V4L2_FIELD_NONE;
      p.bytesperline = ff.planes[0].stride;
      p.sizeimage = ff.planes[0].size;
      p.colorspace = isCompressed(ff.fourcc) ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
    }
  }

  std::int32_t ctrlValue(std::uint32_t id) const FL_REQUIRES(m) {
    const Control& c = ctrls.at(id);
    // In auto mode the device reports what its auto loop chose: the recorded frame's values.
    if (lastFrame) {
      const FrameControls& fc = lastFrame->info.controls;
      const bool ae = ctrls.at(V4L2_CID_EXPOSURE_AUTO).value != V4L2_EXPOSURE_MANUAL;
      const bool awb = ctrls.at(V4L2_CID_AUTO_WHITE_BALANCE).value != 0;
      if (ae && id == V4L2_CID_EXPOSURE_ABSOLUTE && fc.exposure_us) return *fc.exposure_us / 100;
      // The recorded gain is the file's: a NaN, an infinity or one past int32 is clamped to the control's range (a cast
      // of it would be undefined behaviour; found by tests/fuzz's structure-aware recording fuzzer).
      if (ae && id == V4L2_CID_GAIN && fc.analogueGain && std::isfinite(*fc.analogueGain))
        return static_cast<std::int32_t>(
            std::clamp(*fc.analogueGain, static_cast<double>(c.min), static_cast<double>(c.max)));
      if (awb && id == V4L2_CID_WHITE_BALANCE_TEMPERATURE && fc.whiteBalance_K) return *fc.whiteBalance_K;
    }
    return c.value;
  }

  int setCtrl(unsigned long req, std::uint32_t id, std::int32_t v) FL_REQUIRES(m) {
    auto it = ctrls.find(id);
    if (it == ctrls.end()) return reject(req, EINVAL, "unknown control 0x" + std::to_string(id));
    Control& c = it->second;
    if (c.type == V4L2_CTRL_TYPE_MENU) {
      if (v != V4L2_EXPOSURE_MANUAL && v != V4L2_EXPOSURE_APERTURE_PRIORITY)
        return reject(req, EINVAL, std::string(c.name) + ": menu has no item " + std::to_string(v));
      c.value = v;
    } else {
      c.value = std::clamp(v, c.min, c.max);  // the control framework clamps integers
    }
    return 0;
  }

  int ioctl(int fd, unsigned long req, void* arg) FL_REQUIRES(m);
};

// ---- construction -------------------------------------------------------------------------------------------

Status FakeV4l2Io::init(FakeDeviceConfig config) {
  if (feed_.empty()) return makeError(config.path + ": fake device has no frames to play");
  format_ = feed_.front().info.format;
  for (std::size_t i = 0; i < feed_.size(); ++i)
    if (!(feed_[i].info.format == format_))
      return makeError(config.path + ": feed frame " + std::to_string(i) + " is " + feed_[i].info.format.describe() +
                       ", the stream started as " + format_.describe());
  if (!config.multiplanar && format_.planes.size() != 1)
    return makeError(config.path + ": " + format_.describe() + " has " + std::to_string(format_.planes.size()) +
                     " planes: it needs the multi-planar API (multiplanar = true)");
  if (config.maxBuffers < 2 || config.maxBuffers > VIDEO_MAX_FRAME)
    return makeError(config.path + ": maxBuffers must be in 2.." + std::to_string(VIDEO_MAX_FRAME));
  impl_ = std::make_unique<Impl>(*this, std::move(config));
  if (feed_.size() > 1) {
    std::vector<std::int64_t> d;
    for (std::size_t i = 1; i < feed_.size(); ++i)
      d.push_back(checked::diffSat(feed_[i].info.stamp, feed_[i - 1].info.stamp).count());
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    if (d[d.size() / 2] > 0) {
      Lock lock(impl_->m);  // no other thread has the device yet; taken so its state is only touched under it
      impl_->interval = Duration{d[d.size() / 2]};
    }
  }
  return {};
}

Result<std::shared_ptr<FakeV4l2Io>> FakeV4l2Io::fromRecording(std::shared_ptr<const recording::RecordingReader> reader,
                                                              std::string stream, FakeDeviceConfig config) {
  if (!reader) return makeError(config.path + ": no recording");
  std::shared_ptr<FakeV4l2Io> io(new FakeV4l2Io());
  if (stream.empty()) {
    const auto s = reader->streams();
    if (!s.empty()) stream = s.front();
  }
  for (const auto& r : reader->records()) {
    if (r.type != recording::RecordType::Frame) continue;
    auto f = reader->frame(r);
    if (!f || f->info.stream != stream) continue;
    io->feed_.push_back({std::move(f->info), std::move(f->planes)});
  }
  io->keepAlive_ = reader;
  if (Status s = io->init(std::move(config)); !s)
    return makeError(s.error().message + " (stream '" + stream + "' of " + reader->name() + ")");
  return io;
}

Result<std::shared_ptr<FakeV4l2Io>> FakeV4l2Io::fromFrames(std::vector<recording::OwnedFrame> frames,
                                                           FakeDeviceConfig config) {
  std::shared_ptr<FakeV4l2Io> io(new FakeV4l2Io());
  auto owned = std::make_shared<std::vector<recording::OwnedFrame>>(std::move(frames));
  for (const auto& f : *owned) {
    FeedFrame ff{f.info, {}};
    for (const auto& p : f.planeBytes) ff.planes.emplace_back(p.data(), p.size());
    io->feed_.push_back(std::move(ff));
  }
  io->keepAlive_ = owned;
  if (Status s = io->init(std::move(config)); !s) return s.error();
  return io;
}

FakeV4l2Io::~FakeV4l2Io() {
  if (!impl_) return;
  impl_->freeBuffers();
  for (auto& [addr, m] : impl_->maps) {
    ::munmap(addr, m.length);
    ::close(m.memfd);
  }
}

void FakeV4l2Io::unplug() {
  Lock lock(impl_->m);
  impl_->doUnplug();
}

void FakeV4l2Io::replug() {
  Lock lock(impl_->m);
  impl_->present = true;
}

FakeDeviceStats FakeV4l2Io::stats() const {
  Lock lock(impl_->m);
  return impl_->stats;
}

// ---- system calls -------------------------------------------------------------------------------------------

int FakeV4l2Io::open(const std::string& path, int flags) {
  Lock lock(impl_->m);
  if (path != impl_->cfg.path || !impl_->present) return -ENOENT;
  const int fd = impl_->nextFd++;
  impl_->fds[fd] = {impl_->generation, (flags & O_NONBLOCK) != 0};
  return fd;
}

int FakeV4l2Io::close(int fd) {
  Lock lock(impl_->m);
  auto it = impl_->fds.find(fd);
  if (it == impl_->fds.end()) return -EBADF;
  impl_->fds.erase(it);
  if (impl_->owner == fd) impl_->freeBuffers();  // closing the owner releases the queue, as vb2_fop_release
  return 0;
}

void* FakeV4l2Io::mmap(std::size_t length, int prot, int flags, int fd, off_t offset, int* err) {
  Lock lock(impl_->m);
  Impl::Handle* h = nullptr;
  if (int r = impl_->checkHandle(fd, &h); r < 0) {
    *err = -r;
    return nullptr;
  }
  if (!(flags & MAP_SHARED)) {
    *err = EINVAL;
    impl_->stats.rejected.push_back("mmap: EINVAL (MAP_SHARED required)");
    return nullptr;
  }
  const std::size_t key = static_cast<std::size_t>(offset) / kPage;
  const std::size_t np = nplanesOf();
  const std::size_t bi = key / np, pi = key % np;
  if (static_cast<std::size_t>(offset) % kPage != 0 || bi >= impl_->bufs.size()) {
    *err = EINVAL;
    impl_->stats.rejected.push_back("mmap: EINVAL (offset " + std::to_string(offset) + " is no buffer's)");
    return nullptr;
  }
  Impl::Plane& p = impl_->bufs[bi].planes[pi];
  if (length == 0 || length > p.length) {
    *err = EINVAL;
    impl_->stats.rejected.push_back("mmap: EINVAL (length " + std::to_string(length) + " > plane " +
                                    std::to_string(p.length) + ")");
    return nullptr;
  }
  void* addr = ::mmap(nullptr, length, prot, MAP_SHARED, p.memfd, 0);
  if (addr == MAP_FAILED) {
    *err = errno;
    return nullptr;
  }
  ++p.mapped;
  impl_->maps[addr] = {bi, pi, length, ::fcntl(p.memfd, F_DUPFD_CLOEXEC, 0)};
  return addr;
}

int FakeV4l2Io::munmap(void* addr, std::size_t length) {
  Lock lock(impl_->m);
  auto it = impl_->maps.find(addr);
  if (it == impl_->maps.end() || it->second.length != length) return -EINVAL;
  ::munmap(addr, length);
  ::close(it->second.memfd);
  if (it->second.buf < impl_->bufs.size()) {
    Impl::Plane& p = impl_->bufs[it->second.buf].planes[it->second.plane];
    if (p.mapped > 0) --p.mapped;
  }
  impl_->maps.erase(it);
  return 0;
}

int FakeV4l2Io::poll(pollfd* pfds, nfds_t count, int timeout_ms) {
  Lock lock(impl_->m);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  for (;;) {
    int ready = 0;
    std::optional<std::chrono::steady_clock::time_point> due;
    for (nfds_t i = 0; i < count; ++i) {
      pollfd& p = pfds[i];
      p.revents = 0;
      auto it = impl_->fds.find(p.fd);
      if (it == impl_->fds.end()) {
        p.revents = POLLNVAL;
      } else if (!impl_->present || it->second.generation != impl_->generation) {
        p.revents = POLLERR | POLLHUP;
      } else if (!impl_->streaming) {
        p.revents = POLLERR;  // vb2: nothing to wait for on a queue that is not streaming
      } else {
        if (impl_->done.empty()) due = impl_->produce();
        if (!impl_->present)
          p.revents = POLLERR | POLLHUP;
        else if (!impl_->done.empty())
          p.revents = static_cast<short>(p.events & (POLLIN | POLLRDNORM));
      }
      if (p.revents) ++ready;
    }
    if (ready > 0) return ready;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return 0;
    const auto wakeAt = due ? std::min(*due, deadline) : deadline;
    impl_->cv.waitUntil(lock, wakeAt);  // QBUF, STREAMON or unplug from another thread wake us
  }
}

int FakeV4l2Io::ioctl(int fd, unsigned long req, void* arg) {
  Lock lock(impl_->m);
  ++impl_->stats.ioctls;
  return impl_->ioctl(fd, req, arg);
}

std::size_t FakeV4l2Io::nplanesOf() const { return format_.planes.size(); }

int FakeV4l2Io::Impl::ioctl(int fd, unsigned long req, void* arg) {
  Handle* h = nullptr;
  if (int r = checkHandle(fd, &h); r < 0) return reject(req, -r, r == -ENODEV ? "device unplugged" : "bad descriptor");
  auto wrongType = [&](std::uint32_t t) { return t != type; };
  auto notOwner = [&]() FL_REQUIRES(m) { return owner != -1 && owner != fd; };
  switch (req) {
    case VIDIOC_QUERYCAP: {
      auto* c = static_cast<v4l2_capability*>(arg);
      std::memset(c, 0, sizeof *c);
      std::snprintf(reinterpret_cast<char*>(c->driver), sizeof c->driver, "%s", "fl-fake");
      std::snprintf(reinterpret_cast<char*>(c->card), sizeof c->card, "%s", cfg.card.c_str());
      std::snprintf(reinterpret_cast<char*>(c->bus_info), sizeof c->bus_info, "%s", "platform:fl-fake");
      c->version = 0x060100;
      c->device_caps = (mp() ? V4L2_CAP_VIDEO_CAPTURE_MPLANE : V4L2_CAP_VIDEO_CAPTURE) | V4L2_CAP_STREAMING;
      c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* d = static_cast<v4l2_fmtdesc*>(arg);
      if (wrongType(d->type)) return reject(req, EINVAL, "buffer type " + std::to_string(d->type));
      if (d->index != 0) return -EINVAL;  // the end of the list, not a fault
      const std::uint32_t i = d->index, t = d->type;
      std::memset(d, 0, sizeof *d);
      d->index = i;
      d->type = t;
      d->pixelformat = self.format_.fourcc;
      d->flags = isCompressed(self.format_.fourcc) ? V4L2_FMT_FLAG_COMPRESSED : 0;
      std::snprintf(reinterpret_cast<char*>(d->description), sizeof d->description, "%s",
                    fourccToString(self.format_.fourcc).c_str());
      return 0;
    }
    case VIDIOC_G_FMT:
    case VIDIOC_TRY_FMT:
    case VIDIOC_S_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (wrongType(f->type)) return reject(req, EINVAL, "buffer type " + std::to_string(f->type));
      if (req == VIDIOC_S_FMT && (streaming || !bufs.empty()))
        return reject(req, EBUSY, "format change while buffers are allocated");
      fillFormat(*f);
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto* s = static_cast<v4l2_frmsizeenum*>(arg);
      if (s->index != 0 || s->pixel_format != self.format_.fourcc) return -EINVAL;
      s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
      s->discrete = {static_cast<std::uint32_t>(self.format_.width), static_cast<std::uint32_t>(self.format_.height)};
      return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto* s = static_cast<v4l2_frmivalenum*>(arg);
      if (s->index != 0 || s->pixel_format != self.format_.fourcc ||
          s->width != static_cast<std::uint32_t>(self.format_.width) ||
          s->height != static_cast<std::uint32_t>(self.format_.height))
        return -EINVAL;
      s->type = V4L2_FRMIVAL_TYPE_DISCRETE;
      s->discrete = {static_cast<std::uint32_t>(interval.count() / 1000), 1'000'000};
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      if (wrongType(p->type)) return reject(req, EINVAL, "buffer type " + std::to_string(p->type));
      // A fixed-rate sensor: S_PARM answers with the rate it really runs at.
      std::memset(&p->parm.capture, 0, sizeof p->parm.capture);
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe = {static_cast<std::uint32_t>(interval.count() / 1000), 1'000'000};
      p->parm.capture.readbuffers = 0;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      if (wrongType(r->type)) return reject(req, EINVAL, "buffer type " + std::to_string(r->type));
      if (r->memory != V4L2_MEMORY_MMAP) return reject(req, EINVAL, "only MMAP memory is supported");
      if (notOwner()) return reject(req, EBUSY, "another file handle owns the buffers");
      if (streaming) return reject(req, EBUSY, "streaming");
      for (const Buf& b : bufs)
        for (const Plane& p : b.planes)
          if (p.mapped) return reject(req, EBUSY, "buffers are still mapped");
      freeBuffers();
      if (r->count == 0) return 0;
      const std::uint32_t n = std::clamp<std::uint32_t>(r->count, 2, cfg.maxBuffers);
      bufs.resize(n);
      for (std::uint32_t i = 0; i < n; ++i)
        for (std::size_t p = 0; p < nplanes(); ++p) {
          Plane pl;
          pl.length = pageRound(self.format_.planes[p].size);
          pl.memfd = ::memfd_create("fl-fake-v4l2", MFD_CLOEXEC);
          if (pl.memfd < 0 || ::ftruncate(pl.memfd, static_cast<off_t>(pl.length)) != 0) return -ENOMEM;
          void* ptr = ::mmap(nullptr, pl.length, PROT_READ | PROT_WRITE, MAP_SHARED, pl.memfd, 0);
          if (ptr == MAP_FAILED) return -ENOMEM;
          pl.ptr = static_cast<std::uint8_t*>(ptr);
          bufs[i].planes.push_back(pl);
        }
      r->count = n;
      r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
      owner = fd;
      return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF:
    case VIDIOC_DQBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (wrongType(b->type)) return reject(req, EINVAL, "buffer type " + std::to_string(b->type));
      if (b->memory != V4L2_MEMORY_MMAP) return reject(req, EINVAL, "memory type " + std::to_string(b->memory));
      if (req != VIDIOC_QUERYBUF && notOwner()) return reject(req, EBUSY, "another file handle owns the buffers");
      if (mp() && (b->m.planes == nullptr || b->length < nplanes()))
        return reject(req, EINVAL, "multi-planar call needs an array of " + std::to_string(nplanes()) + " planes");
      if (bufs.empty()) return reject(req, EINVAL, "no buffers allocated (REQBUFS first)");
      if (req == VIDIOC_DQBUF) {
        if (!streaming) return reject(req, EINVAL, "not streaming");
        if (done.empty()) produce();
        if (done.empty()) {
          if (h->nonblock) return -EAGAIN;
          return reject(req, EIO, "blocking DQBUF with no frame coming (the fake does not block)");
        }
        const std::uint32_t idx = done.front();
        done.pop_front();
        Buf& buf = bufs[idx];
        buf.st = St::Dequeued;
        b->index = idx;
        b->flags = buf.flags | V4L2_BUF_FLAG_MAPPED;
        b->field = V4L2_FIELD_NONE;
        b->timestamp = buf.stamp;
        b->sequence = buf.sequence;
        if (mp()) {
          for (std::size_t p = 0; p < nplanes(); ++p) {
            b->m.planes[p].bytesused = buf.planes[p].bytesUsed;
            b->m.planes[p].length = static_cast<std::uint32_t>(buf.planes[p].length);
            b->m.planes[p].data_offset = 0;
          }
        } else {
          b->bytesused = buf.planes[0].bytesUsed;
          b->length = static_cast<std::uint32_t>(buf.planes[0].length);
        }
        return 0;
      }
      if (b->index >= bufs.size())
        return reject(req, EINVAL, "buffer index " + std::to_string(b->index) + " >= " + std::to_string(bufs.size()));
      Buf& buf = bufs[b->index];
      if (req == VIDIOC_QUERYBUF) {
        b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | (buf.st == St::Queued ? V4L2_BUF_FLAG_QUEUED : 0u) |
                   (buf.st == St::Done ? V4L2_BUF_FLAG_DONE : 0u) | (buf.planes[0].mapped ? V4L2_BUF_FLAG_MAPPED : 0u);
        if (mp()) {
          for (std::size_t p = 0; p < nplanes(); ++p) {
            b->m.planes[p].length = static_cast<std::uint32_t>(buf.planes[p].length);
            b->m.planes[p].m.mem_offset = static_cast<std::uint32_t>((b->index * nplanes() + p) * kPage);
          }
          b->length = static_cast<std::uint32_t>(nplanes());
        } else {
          b->length = static_cast<std::uint32_t>(buf.planes[0].length);
          b->m.offset = static_cast<std::uint32_t>(b->index * kPage);
        }
        return 0;
      }
      // QBUF
      if (buf.st != St::Dequeued)
        return reject(req, EINVAL, "buffer " + std::to_string(b->index) + " is already queued");
      buf.st = St::Queued;
      queued.push_back(b->index);
      cv.notifyAll();
      return 0;
    }
    case VIDIOC_EXPBUF: {
      auto* x = static_cast<v4l2_exportbuffer*>(arg);
      if (wrongType(x->type)) return reject(req, EINVAL, "buffer type " + std::to_string(x->type));
      if (x->index >= bufs.size() || x->plane >= nplanes())
        return reject(req, EINVAL, "buffer " + std::to_string(x->index) + " plane " + std::to_string(x->plane));
      if (x->flags & ~static_cast<std::uint32_t>(O_CLOEXEC | O_ACCMODE)) return reject(req, EINVAL, "flags");
      x->fd = ::fcntl(bufs[x->index].planes[x->plane].memfd, F_DUPFD_CLOEXEC, 0);
      return x->fd < 0 ? -errno : 0;
    }
    case VIDIOC_STREAMON:
    case VIDIOC_STREAMOFF: {
      const std::uint32_t t = *static_cast<std::uint32_t*>(arg);
      if (wrongType(t)) return reject(req, EINVAL, "buffer type " + std::to_string(t));
      if (notOwner()) return reject(req, EBUSY, "another file handle owns the buffers");
      if (req == VIDIOC_STREAMON) {
        if (bufs.empty()) return reject(req, EINVAL, "no buffers allocated (REQBUFS first)");
        if (streaming) return 0;  // vb2: already streaming is not an error
        streaming = true;
        if (cfg.faults.stallBefore && feedPos >= *cfg.faults.stallBefore && !cfg.faults.stallSurvivesRestart)
          stallCleared = true;
        paceWall = std::chrono::steady_clock::now();
        std::uint32_t seq = 0;
        if (cfg.loop || feedPos < self.feed_.size()) feedAt(feedPos, &paceStamp, &seq);
        cv.notifyAll();
        return 0;
      }
      streaming = false;
      for (Buf& b : bufs) b.st = St::Dequeued;
      queued.clear();
      done.clear();
      return 0;
    }
    case VIDIOC_QUERYCTRL: {
      auto* q = static_cast<v4l2_queryctrl*>(arg);
      auto it = ctrls.find(q->id);
      if (it == ctrls.end()) return -EINVAL;  // "no such control" is how applications probe
      const Control& c = it->second;
      const std::uint32_t id = q->id;
      std::memset(q, 0, sizeof *q);
      q->id = id;
      q->type = c.type;
      std::snprintf(reinterpret_cast<char*>(q->name), sizeof q->name, "%s", c.name);
      q->minimum = c.min;
      q->maximum = c.max;
      q->step = c.step;
      q->default_value = c.def;
      return 0;
    }
    case VIDIOC_G_CTRL:
    case VIDIOC_S_CTRL: {
      auto* c = static_cast<v4l2_control*>(arg);
      if (!ctrls.count(c->id)) return reject(req, EINVAL, "unknown control " + std::to_string(c->id));
      if (req == VIDIOC_S_CTRL) return setCtrl(req, c->id, c->value);
      c->value = ctrlValue(c->id);
      return 0;
    }
    case VIDIOC_G_EXT_CTRLS:
    case VIDIOC_S_EXT_CTRLS: {
      auto* cs = static_cast<v4l2_ext_controls*>(arg);
      if (cs->count > 0 && cs->controls == nullptr) return reject(req, EINVAL, "no control array");
      for (std::uint32_t i = 0; i < cs->count; ++i)
        if (!ctrls.count(cs->controls[i].id)) {
          cs->error_idx = i;
          return reject(req, EINVAL, "unknown control " + std::to_string(cs->controls[i].id));
        }
      for (std::uint32_t i = 0; i < cs->count; ++i) {
        if (req == VIDIOC_G_EXT_CTRLS) {
          cs->controls[i].value = ctrlValue(cs->controls[i].id);
        } else if (int r = setCtrl(req, cs->controls[i].id, cs->controls[i].value); r < 0) {
          cs->error_idx = i;
          return r;
        }
      }
      return 0;
    }
    default: return reject(req, ENOTTY, "not implemented by the fake device");
  }
}

}  // namespace facelight::drivers::v4l2
