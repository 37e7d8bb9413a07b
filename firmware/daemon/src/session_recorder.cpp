#include "facelight/daemon/session_recorder.hpp"

#include <system_error>

namespace facelight::daemon {

using drivers::recording::RecordingWriter;
using drivers::recording::StreamEvent;

namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

constexpr std::size_t kSpareBuffers = 8;  ///< plane buffers kept for the next copies

/// What a queued item is counted under when it is left out: the frame's stream, or its kind.
std::string kindOf(const auto& item) {
  return std::visit(Overloaded{[](const auto& f) -> std::string { return f.info.stream; },
                               [](const ImuSample&) -> std::string { return "imu"; },
                               [](const GpioEvent&) -> std::string { return "gpio"; },
                               [](const StreamEvent&) -> std::string { return "events"; }},
                    item);
}

std::optional<Timestamp> stampOf(const auto& item) {
  return std::visit(Overloaded{[](const auto& f) -> std::optional<Timestamp> { return f.info.stamp; },
                               [](const ImuSample& s) -> std::optional<Timestamp> { return s.stamp; },
                               [](const GpioEvent& g) -> std::optional<Timestamp> { return g.stamp; },
                               [](const StreamEvent& e) -> std::optional<Timestamp> { return e.event.stamp; }},
                    item);
}

/// The name as text safe to show anywhere: printable ASCII as it is, every other byte as \xNN.
std::string shown(std::string_view name) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char ch : name) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7f) {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

/// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing past U+10FFFF).
bool validUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    unsigned char lo = 0x80, hi = 0xbf;  // the second byte's range
    if (c < 0x80) {
      ++i;
      continue;
    }
    if (c >= 0xc2 && c <= 0xdf) {
      n = 1;
    } else if (c >= 0xe0 && c <= 0xef) {
      n = 2;
      if (c == 0xe0) lo = 0xa0;
      if (c == 0xed) hi = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      n = 3;
      if (c == 0xf0) lo = 0x90;
      if (c == 0xf4) hi = 0x8f;
    } else {
      return false;
    }
    if (s.size() - i <= n) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xbf)) return false;
    }
    i += n + 1;
  }
  return true;
}

}  // namespace

std::optional<std::string> SessionRecorder::badName(std::string_view name) {
  // The name comes from a request (`record start NAME`) and becomes a file name, the answer's JSON and an event:
  // a bare file name of printable text, so it is safe in all three (invalid UTF-8 made every later JSON dump throw).
  const std::string quoted = "recording name '" + shown(name) + "': ";
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string_view::npos)
    return quoted + "a file name, without folders";
  if (name.size() > 255) return quoted + "a file name of at most 255 bytes, it has " + std::to_string(name.size());
  for (const char ch : name)
    if (const auto c = static_cast<unsigned char>(ch); c < 0x20 || c == 0x7f)
      return quoted + "a file name of printable characters (it holds control characters)";
  if (!validUtf8(name)) return quoted + "a file name in UTF-8 (it holds bytes that are not)";
  return std::nullopt;
}

SessionRecorder::~SessionRecorder() { (void)stop(); }

Result<std::string> SessionRecorder::start(const std::string& name, const std::string& metadata) {
  if (!enabled()) return makeError("recording is off (facelightd --record-dir)");
  if (auto bad = badName(name)) return makeError(*bad);
  Lock control(control_);
  if (Status s = collectEnded(); !s) return s.error();  // before a file is made
  std::error_code ec;
  std::filesystem::create_directories(settings_.dir, ec);
  if (ec) return makeError("recording folder " + settings_.dir.string() + ": " + ec.message());
  const std::filesystem::space_info space = std::filesystem::space(settings_.dir, ec);
  if (ec) return makeError("recording folder " + settings_.dir.string() + ": " + ec.message());
  constexpr std::uint64_t kMiB = std::uint64_t{1} << 20;
  if (space.available <= settings_.keepFreeBytes)
    return makeError("recording folder " + settings_.dir.string() + ": " + std::to_string(space.available / kMiB) +
                     " MiB free, and a recording leaves " + std::to_string(settings_.keepFreeBytes / kMiB) +
                     " MiB free: nothing to record into");
  drivers::recording::WriterLimits limits = settings_.limits;
  const std::uint64_t room = space.available - settings_.keepFreeBytes;
  if (limits.maxBytes == 0 || limits.maxBytes > room) limits.maxBytes = room;
  const std::filesystem::path path = settings_.dir / name;
  auto sink = drivers::recording::openFileSink(path.string());
  if (!sink) return sink.error();
  auto begun = begin(std::move(*sink), metadata, limits);
  if (!begun) {
    // The file is ours (the sink made it, never over an existing one) and holds no session: a header, perhaps part
    // of the metadata. Left, it would take the name and read as an empty recording.
    std::filesystem::remove(path, ec);
    if (ec) return makeError(begun.error().message + "; and the partial file " + path.string() + ": " + ec.message());
  }
  return begun;
}

Result<std::string> SessionRecorder::start(std::unique_ptr<drivers::recording::ByteSink> sink,
                                           const std::string& metadata) {
  Lock control(control_);
  if (Status s = collectEnded(); !s) return s.error();
  return begin(std::move(sink), metadata, settings_.limits);
}

Status SessionRecorder::collectEnded() {
  if (!thread_.joinable()) return {};
  {
    Lock lock(m_);
    if (summary_ && summary_->open) return makeError("already recording to " + summary_->file);
  }
  thread_.join();  // the last one ended by itself (a limit, a full disk) and was not collected
  return {};
}

Result<std::string> SessionRecorder::begin(std::unique_ptr<drivers::recording::ByteSink> sink,
                                           const std::string& metadata, drivers::recording::WriterLimits limits) {
  if (!sink) return makeError("recording: no file");
  const std::string file = sink->name();
  auto writer = RecordingWriter::create(std::move(sink), limits);
  if (!writer) return writer.error();
  if (!metadata.empty())
    if (Status s = (*writer)->writeMetadata(metadata); !s) return s.error();
  {
    Lock lock(m_);
    summary_ = RecordingSummary{};
    summary_->file = file;
    summary_->open = true;
    summary_->state = "open";
    summary_->limitBytes = limits.maxBytes;
    summary_->records = (*writer)->recordsWritten();
    summary_->bytes = (*writer)->bytesWritten();
    queue_.clear();
    queuedBytes_ = 0;
    closing_ = false;
    firstStamp_.reset();
    lastStamp_.reset();
  }
  accepting_ = true;
  thread_ = std::thread([this, w = std::move(*writer)]() mutable { writeLoop(std::move(w)); });
  return file;
}

Result<RecordingSummary> SessionRecorder::stop() {
  Lock control(control_);
  if (!thread_.joinable()) return makeError("not recording");
  accepting_ = false;
  {
    Lock lock(m_);
    closing_ = true;
  }
  cv_.notifyAll();
  thread_.join();
  Lock lock(m_);
  return *summary_;
}

std::optional<RecordingSummary> SessionRecorder::status() const {
  Lock lock(m_);
  return summary_;
}

void SessionRecorder::offer(const drivers::Frame& frame) {
  if (!recording() || !frame.valid()) return;
  std::size_t bytes = 0;
  for (const drivers::FramePlane& p : frame.planes()) bytes += p.bytesUsed;
  // The copy is made here, on the capture thread, so that the pool's buffer is not held for the disk — unless the
  // writer is too far behind to take it (then nothing is copied; push() checks again after the copy).
  OwnedFrame f{frame.info(), {}, {}};
  {
    Lock lock(m_);
    if (!summary_ || !summary_->open || closing_) return;
    if (queuedBytes_ + bytes > settings_.queueBytes) {
      ++summary_->dropped[frame.info().stream];
      return;
    }
    for (std::size_t i = 0; i < frame.planes().size() && !spare_.empty(); ++i) {
      f.planes.push_back(std::move(spare_.back()));
      spare_.pop_back();
    }
  }
  f.planes.resize(frame.planes().size());
  for (std::size_t i = 0; i < frame.planes().size(); ++i) {
    const drivers::FramePlane& p = frame.planes()[i];
    f.planes[i].assign(p.data, p.data + p.bytesUsed);  // within a recycled buffer's capacity: no allocation
    f.strides.push_back(p.stride);
  }
  push(std::move(f), bytes);
}

void SessionRecorder::offer(const ImuSample& sample) {
  if (recording()) push(sample, sizeof(ImuSample));
}

void SessionRecorder::offer(const GpioEvent& event) {
  if (recording()) push(event, sizeof(GpioEvent) + event.line.size());
}

void SessionRecorder::offer(const StreamEvent& event) {
  if (recording()) push(event, sizeof(StreamEvent) + event.event.detail.size());
}

void SessionRecorder::push(Item item, std::size_t bytes) {
  {
    Lock lock(m_);
    if (!summary_ || !summary_->open || closing_) return;  // stopped between recording() and here
    if (queuedBytes_ + bytes > settings_.queueBytes) {
      ++summary_->dropped[kindOf(item)];
      if (auto* f = std::get_if<OwnedFrame>(&item)) recycle(*f);
      return;
    }
    queuedBytes_ += bytes;
    queue_.emplace_back(std::move(item), bytes);
  }
  cv_.notifyOne();
}

void SessionRecorder::recycle(OwnedFrame& f) {
  for (auto& plane : f.planes)
    if (spare_.size() < kSpareBuffers) spare_.push_back(std::move(plane));
}

void SessionRecorder::writeLoop(std::unique_ptr<RecordingWriter> writer) {
  for (;;) {
    std::optional<Item> item;
    {
      Lock lock(m_);
      cv_.wait(lock, [&]() FL_REQUIRES(m_) { return !queue_.empty() || closing_; });
      if (queue_.empty()) break;  // closing, and everything queued is written
      item = std::move(queue_.front().first);
      queuedBytes_ -= queue_.front().second;
      queue_.pop_front();
    }
    const Status written =
        std::visit(Overloaded{[&](const OwnedFrame& f) {
                                std::vector<drivers::FramePlane> planes;
                                for (std::size_t i = 0; i < f.planes.size(); ++i)
                                  planes.push_back({f.planes[i].data(), f.planes[i].size(), f.strides[i], -1, 0});
                                return writer->writeFrame(f.info, planes);
                              },
                              [&](const ImuSample& s) { return writer->writeImu(s); },
                              [&](const GpioEvent& g) { return writer->writeGpio(g); },
                              [&](const StreamEvent& e) { return writer->writeEvent(e); }},
                   *item);
    Lock lock(m_);
    RecordingSummary& s = *summary_;
    s.records = writer->recordsWritten();
    s.bytes = writer->bytesWritten();
    if (!written && writer->state() == drivers::recording::WriterState::Open) {
      // This one record was refused (a frame the format cannot hold): left out, the recording goes on.
      ++s.dropped[kindOf(*item)];
      s.message = written.error().message;
      continue;
    }
    if (!written) {
      // The writer refuses from now on: the recording ends here, and what was still queued is left out.
      accepting_ = false;
      s.state = std::string(drivers::recording::toString(writer->state()));
      s.message = writer->stateMessage().empty() ? written.error().message : writer->stateMessage();
      ++s.dropped[kindOf(*item)];
      for (const auto& [rest, bytes] : queue_) ++s.dropped[kindOf(rest)];
      queue_.clear();
      queuedBytes_ = 0;
      break;
    }
    std::visit(
        Overloaded{[&](const OwnedFrame& f) { ++s.frames[f.info.stream]; }, [&](const ImuSample&) { ++s.imuSamples; },
                   [&](const GpioEvent&) { ++s.gpioEvents; }, [&](const StreamEvent&) { ++s.sourceEvents; }},
        *item);
    if (const auto t = stampOf(*item)) {
      if (!firstStamp_ || *t < *firstStamp_) firstStamp_ = *t;
      if (!lastStamp_ || *t > *lastStamp_) lastStamp_ = *t;
      s.seconds = std::chrono::duration<double>(*lastStamp_ - *firstStamp_).count();
    }
    if (auto* f = std::get_if<OwnedFrame>(&*item)) recycle(*f);  // here, where the analysis sees m_ held
  }
  const Status synced = writer->sync();
  const std::uint64_t bytes = writer->bytesWritten();
  writer.reset();  // closes the file
  Lock lock(m_);
  RecordingSummary& s = *summary_;
  s.open = false;
  s.bytes = bytes;
  if (s.state == "open") s.state = "stopped";
  if (!synced && s.message.empty()) s.message = synced.error().message;
}

}  // namespace facelight::daemon
