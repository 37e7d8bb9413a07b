#include "facelight/drivers/frame_source.hpp"

#include <time.h>

#include <cstring>

#include "facelight/core/checked.hpp"

namespace facelight::drivers {

std::string fourccToString(std::uint32_t code) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((code >> (8 * i)) & 0xffu);
    s[static_cast<std::size_t>(i)] = (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  return s;
}

std::optional<PixelFormat> pixelFormatOf(std::uint32_t code) {
  switch (code) {
    case fourcc::kGrey: return PixelFormat::Gray8;
    case fourcc::kRgb24: return PixelFormat::Rgb8;
    case fourcc::kBgr24: return PixelFormat::Bgr8;
    case fourcc::kYuyv: return PixelFormat::Yuyv;
    case fourcc::kNv12:
    case fourcc::kNv12M: return PixelFormat::Nv12;
    default: return std::nullopt;
  }
}

std::uint32_t fourccOf(PixelFormat f) {
  switch (f) {
    case PixelFormat::Gray8: return fourcc::kGrey;
    case PixelFormat::Rgb8: return fourcc::kRgb24;
    case PixelFormat::Bgr8: return fourcc::kBgr24;
    case PixelFormat::Yuyv: return fourcc::kYuyv;
    case PixelFormat::Nv12: return fourcc::kNv12;
  }
  return 0;
}

bool isCompressed(std::uint32_t code) { return code == fourcc::kMjpeg || code == fourcc::kJpeg; }

std::vector<PlaneGeometry> planeGeometry(std::uint32_t code, int width, int height) {
  if (width <= 0 || height <= 0) return {};
  const auto w = static_cast<std::uint32_t>(width);
  const auto h = static_cast<std::uint32_t>(height);
  switch (code) {
    case fourcc::kGrey: return {{w, h}};
    case fourcc::kRgb24:
    case fourcc::kBgr24: return {{3 * w, h}};
    case fourcc::kYuyv: return {{2 * w, h}};
    case fourcc::kNv12: return {{w, h + (h + 1) / 2}};  // one buffer: Y rows then UV rows, same stride
    case fourcc::kNv12M: return {{w, h}, {w, (h + 1) / 2}};
    default: return {};
  }
}

std::string FrameFormat::describe() const {
  std::string s = fourccToString(fourcc) + " " + std::to_string(width) + "x" + std::to_string(height);
  for (std::size_t i = 0; i < planes.size(); ++i) {
    s += " plane" + std::to_string(i) + "(stride " + std::to_string(planes[i].stride) + ", size " +
         std::to_string(planes[i].size) + ")";
  }
  return s;
}

Status FrameFormat::validate() const {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    return makeError("frame format " + describe() + ": size out of range 1..16384");
  if (planes.empty() || planes.size() > 3) return makeError("frame format " + describe() + ": needs 1..3 planes");
  if (isCompressed(fourcc)) {
    if (planes.size() != 1) return makeError("frame format " + describe() + ": compressed data has one plane");
    return {};
  }
  const auto geo = planeGeometry(fourcc, width, height);
  if (geo.empty()) return makeError("frame format " + describe() + ": unknown pixel format");
  if (geo.size() != planes.size())
    return makeError("frame format " + describe() + ": " + fourccToString(fourcc) + " has " +
                     std::to_string(geo.size()) + " plane(s), got " + std::to_string(planes.size()));
  if ((fourcc == fourcc::kYuyv || fourcc == fourcc::kNv12 || fourcc == fourcc::kNv12M) && (width % 2) != 0)
    return makeError("frame format " + describe() + ": needs an even width");
  for (std::size_t i = 0; i < geo.size(); ++i) {
    if (planes[i].stride < geo[i].rowBytes)
      return makeError("frame format " + describe() + ": plane " + std::to_string(i) + " stride " +
                       std::to_string(planes[i].stride) + " is shorter than a row of " +
                       std::to_string(geo[i].rowBytes) + " bytes");
    const std::uint64_t need = std::uint64_t{planes[i].stride} * (geo[i].rows - 1) + geo[i].rowBytes;
    if (planes[i].size < need)
      return makeError("frame format " + describe() + ": plane " + std::to_string(i) + " size " +
                       std::to_string(planes[i].size) + " is smaller than its " + std::to_string(geo[i].rows) +
                       " rows (" + std::to_string(need) + " bytes)");
  }
  return {};
}

Frame Frame::make(FrameInfo info, std::vector<FramePlane> planes, std::function<void()> release,
                  std::shared_ptr<const void> keepAlive) {
  auto h = std::make_shared<Holder>();
  h->info = std::move(info);
  h->planes = std::move(planes);
  h->release = std::move(release);
  h->keepAlive = std::move(keepAlive);
  Frame f;
  f.h_ = std::move(h);
  return f;
}

Result<ImageView> Frame::image() const {
  if (!h_) return makeError("frame: empty handle");
  const FrameFormat& f = h_->info.format;
  const auto pf = pixelFormatOf(f.fourcc);
  if (!pf) return makeError("frame " + h_->info.stream + ": " + fourccToString(f.fourcc) + " is not a raw format");
  if (h_->planes.empty()) return makeError("frame " + h_->info.stream + ": no planes");
  const FramePlane& p0 = h_->planes[0];
  if (f.fourcc == fourcc::kNv12M) {
    if (h_->planes.size() < 2 ||
        h_->planes[1].data != p0.data + static_cast<std::size_t>(p0.stride) * static_cast<std::size_t>(f.height) ||
        h_->planes[1].stride != p0.stride)
      return makeError("frame " + h_->info.stream + ": NV12M planes are not contiguous; read planes() instead");
  } else {
    const auto geo = planeGeometry(f.fourcc, f.width, f.height);
    const std::uint64_t need = std::uint64_t{p0.stride} * (geo[0].rows - 1) + geo[0].rowBytes;
    if (p0.bytesUsed < need)
      return makeError("frame " + h_->info.stream + " #" + std::to_string(h_->info.sequence) + ": " +
                       std::to_string(p0.bytesUsed) + " bytes used, a full image needs " + std::to_string(need));
  }
  ImageView v{p0.data, f.width, f.height, p0.stride, *pf};
  if (Status s = v.validate(); !s) return s.error();
  return v;
}

std::string_view toString(SourceEventKind k) {
  switch (k) {
    case SourceEventKind::FrameDropped: return "frame-dropped";
    case SourceEventKind::Stall: return "stall";
    case SourceEventKind::StreamRestarted: return "stream-restarted";
    case SourceEventKind::Disconnected: return "disconnected";
    case SourceEventKind::Reconnected: return "reconnected";
    case SourceEventKind::CorruptFrame: return "corrupt-frame";
    case SourceEventKind::TimestampReordered: return "timestamp-reordered";
    case SourceEventKind::PoolExhausted: return "pool-exhausted";
    case SourceEventKind::EndOfStream: return "end-of-stream";
  }
  return "unknown";
}

void EventLog::record(SourceEvent e) {
  Lock lock(mutex_);
  switch (e.kind) {
    case SourceEventKind::FrameDropped: stats_.dropped += e.count; break;
    case SourceEventKind::Stall: ++stats_.stalls; break;
    case SourceEventKind::StreamRestarted: ++stats_.restarts; break;
    case SourceEventKind::Disconnected: ++stats_.disconnects; break;
    case SourceEventKind::Reconnected: ++stats_.reconnects; break;
    case SourceEventKind::CorruptFrame: ++stats_.corrupt; break;
    case SourceEventKind::TimestampReordered: ++stats_.reordered; break;
    case SourceEventKind::PoolExhausted: ++stats_.poolExhausted; break;
    case SourceEventKind::EndOfStream: break;
  }
  if (events_.size() >= capacity_) events_.erase(events_.begin());
  events_.push_back(std::move(e));
}

void EventLog::countFrame() {
  Lock lock(mutex_);
  ++stats_.frames;
}

FrameSourceStats EventLog::stats() const {
  Lock lock(mutex_);
  return stats_;
}

std::vector<SourceEvent> EventLog::take() {
  Lock lock(mutex_);
  std::vector<SourceEvent> out;
  out.swap(events_);
  return out;
}

std::uint64_t SequenceTracker::observe(std::uint32_t sequence, Timestamp stamp, const std::string& who, EventLog& log) {
  std::uint64_t missing = 0;
  if (have_) {
    // Unsigned difference handles the 32-bit wrap of the device counter.
    const std::uint32_t step = sequence - lastSeq_;
    if (step > 1 && step < 0x80000000u) {
      missing = step - 1;
      log.record({SourceEventKind::FrameDropped, stamp, missing,
                  who + ": sequence jumped from " + std::to_string(lastSeq_) + " to " + std::to_string(sequence)});
    }
    if (stamp < lastStamp_) {
      // Saturating: a stamp is whatever the device or the file says (INT64_MIN after a positive one overflowed).
      log.record({SourceEventKind::TimestampReordered, stamp, 1,
                  who + ": frame #" + std::to_string(sequence) + " stamped " +
                      std::to_string(checked::diffSat(lastStamp_, stamp).count()) + " ns before its predecessor"});
    }
  }
  have_ = true;
  lastSeq_ = sequence;
  lastStamp_ = stamp;
  return missing;
}

Timestamp monotonicNow() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{Duration{std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec}};
}

}  // namespace facelight::drivers
