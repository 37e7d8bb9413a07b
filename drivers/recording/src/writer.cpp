#include "facelight/drivers/recording/writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include "facelight/core/checked.hpp"

namespace facelight::drivers::recording {

namespace {

/// Closes the descriptor it owns.
class FileSink final : public ByteSink {
 public:
  FileSink(int fd, std::string path) : fd_(fd), path_(std::move(path)) {
    struct stat st {};
    // A device or pipe (/dev/null, a FIFO) has nothing to make durable: its sync() is a no-op, not an EINVAL.
    regular_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  }
  ~FileSink() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  Status append(std::span<const iovec> iov) override {
    std::vector<iovec> rest(iov.begin(), iov.end());
    std::size_t first = 0;
    const std::uint64_t before = size_;
    while (first < rest.size()) {
      const int n = static_cast<int>(std::min<std::size_t>(rest.size() - first, IOV_MAX));
      const ssize_t w = ::writev(fd_, rest.data() + first, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        lastErrno_ = errno;
        rollback(before);
        return makeError(path_ + ": write failed after " + std::to_string(before) +
                         " bytes: " + std::strerror(lastErrno_));
      }
      size_ += static_cast<std::uint64_t>(w);
      auto left = static_cast<std::size_t>(w);
      while (first < rest.size() && left >= rest[first].iov_len) left -= rest[first++].iov_len;
      if (first < rest.size()) {
        rest[first].iov_base = static_cast<char*>(rest[first].iov_base) + left;
        rest[first].iov_len -= left;
      }
    }
    return {};
  }
  Status sync() override {
    if (!regular_) return {};
    while (::fdatasync(fd_) != 0) {
      if (errno == EINTR) continue;
      lastErrno_ = errno;
      return makeError(path_ + ": fdatasync: " + std::strerror(lastErrno_));
    }
    if (!dirSynced_) {
      // A new file's name lives in its directory: without this a power cut may keep the data and lose the name.
      const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
      const int d = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (d < 0 || ::fsync(d) != 0) {
        lastErrno_ = errno;
        if (d >= 0) ::close(d);
        return makeError(path_ + ": fsync of its directory: " + std::strerror(lastErrno_));
      }
      ::close(d);
      dirSynced_ = true;
    }
    return {};
  }
  std::uint64_t size() const override { return size_; }
  int lastErrno() const override { return lastErrno_; }
  std::string name() const override { return path_; }

 private:
  void rollback(std::uint64_t to) {
    // A short write must not leave half a record: cut back to the last whole one (best effort).
    if (::ftruncate(fd_, static_cast<off_t>(to)) == 0) {
      size_ = to;
      (void)::lseek(fd_, 0, SEEK_END);
    }
  }
  int fd_;
  std::string path_;
  std::uint64_t size_ = 0;
  int lastErrno_ = 0;
  bool regular_ = false;
  bool dirSynced_ = false;
};

}  // namespace

Result<std::unique_ptr<ByteSink>> openFileSink(const std::string& path, bool overwrite) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | O_APPEND | (overwrite ? O_TRUNC : O_EXCL);
  const int fd = ::open(path.c_str(), flags, 0644);
  if (fd < 0)
    return makeError(path + ": cannot create recording: " + std::strerror(errno) +
                     (errno == EEXIST ? " (refusing to overwrite an existing recording)" : ""));
  return std::unique_ptr<ByteSink>(std::make_unique<FileSink>(fd, path));
}

std::string_view toString(WriterState s) {
  switch (s) {
    case WriterState::Open: return "open";
    case WriterState::LimitReached: return "limit-reached";
    case WriterState::DiskFull: return "disk-full";
    case WriterState::Failed: return "failed";
  }
  return "unknown";
}

Result<std::unique_ptr<RecordingWriter>> RecordingWriter::create(std::unique_ptr<ByteSink> sink, WriterLimits limits) {
  if (!sink) return makeError("recording writer: no sink");
  if (sink->size() != 0) return makeError(sink->name() + ": recording sink is not empty");
  ByteWriter h;
  h.bytes({reinterpret_cast<const std::uint8_t*>(kFileMagic), sizeof kFileMagic});
  h.u16(kVersionMajor);
  h.u16(kVersionMinor);
  h.u32(crc32(h.data()));
  const iovec iov{const_cast<std::uint8_t*>(h.data().data()), h.data().size()};
  if (Status s = sink->append({&iov, 1}); !s) return s.error();
  return std::unique_ptr<RecordingWriter>(new RecordingWriter(std::move(sink), limits));
}

RecordingWriter::RecordingWriter(std::unique_ptr<ByteSink> sink, WriterLimits limits)
    : sink_(std::move(sink)), limits_(std::move(limits)) {
  lastSync_ = now();
}

RecordingWriter::~RecordingWriter() {
  // Best effort: close() is where a failure is heard; here it can only be dropped.
  if (!closed_) (void)sync();
}

Timestamp RecordingWriter::now() const { return limits_.clock ? limits_.clock() : monotonicNow(); }

bool RecordingWriter::syncDue() const {
  const std::uint64_t unsynced = sink_->size() - durableBytes_;
  if (unsynced == 0) return false;
  if (limits_.syncEveryBytes != 0 && unsynced >= limits_.syncEveryBytes) return true;
  if (limits_.syncEveryRecords != 0 && records_ % limits_.syncEveryRecords == 0) return true;
  return limits_.syncInterval.count() > 0 && checked::diffSat(now(), lastSync_) >= limits_.syncInterval;
}

Status RecordingWriter::sync() {
  if (syncFailed_) return makeError(stateMessage_);
  const std::uint64_t size = sink_->size();
  if (size == durableBytes_) return {};
  if (Status s = sink_->sync(); !s) {
    // Reported like a failed write, and final: after a failed fdatasync the kernel may have dropped the dirty pages
    // (a second one would then succeed and prove nothing), so what is durable is only what the last sync made so.
    syncFailed_ = true;
    const bool full = sink_->lastErrno() == ENOSPC || sink_->lastErrno() == EDQUOT;
    state_ = full ? WriterState::DiskFull : WriterState::Failed;
    stateMessage_ = s.error().message + "; the recording is durable up to byte " + std::to_string(durableBytes_) +
                    " (record " + std::to_string(durableRecords_) + "); the " + std::to_string(size - durableBytes_) +
                    " bytes after it (" + std::to_string(records_ - durableRecords_) +
                    " records) are written but may not survive a power cut";
    return makeError(stateMessage_);
  }
  durableBytes_ = size;
  durableRecords_ = records_;
  lastSync_ = now();
  ++syncs_;
  return {};
}

Status RecordingWriter::close() {
  if (closed_) return syncFailed_ ? Status(makeError(stateMessage_)) : Status{};
  Status s = sync();
  closed_ = true;
  return s;
}

Status RecordingWriter::append(RecordType type, std::span<const std::uint8_t> head, std::span<const FramePlane> planes,
                               std::optional<Timestamp> stamp) {
  if (closed_) return makeError(sink_->name() + ": recording is closed (close() was called)");
  if (state_ != WriterState::Open) return makeError(sink_->name() + ": recording is closed (" + stateMessage_ + ")");
  std::uint64_t length = head.size();
  for (const FramePlane& p : planes) length += p.bytesUsed;
  if (length > kMaxRecordPayload)
    return makeError(sink_->name() + ": a " + std::string(toString(type)) + " record of " + std::to_string(length) +
                     " bytes exceeds the format's " + std::to_string(kMaxRecordPayload) + "-byte limit");
  const std::uint64_t total = kRecordHeaderSize + length;
  if (limits_.maxBytes != 0 && sink_->size() + total > limits_.maxBytes) {
    state_ = WriterState::LimitReached;
    stateMessage_ = "size limit of " + std::to_string(limits_.maxBytes) + " bytes reached after " +
                    std::to_string(records_) + " records";
    return makeError(sink_->name() + ": " + stateMessage_);
  }
  if (stamp && limits_.maxDuration.count() > 0) {
    if (!firstStamp_) firstStamp_ = stamp;
    if (checked::diffSat(*stamp, *firstStamp_) > limits_.maxDuration) {  // stamps are what the device said
      state_ = WriterState::LimitReached;
      stateMessage_ = "duration limit of " +
                      std::to_string(std::chrono::duration<double>(limits_.maxDuration).count()) + " s reached after " +
                      std::to_string(records_) + " records";
      return makeError(sink_->name() + ": " + stateMessage_);
    }
  }
  ByteWriter hdr;
  hdr.u32(kRecordSync);
  hdr.u16(static_cast<std::uint16_t>(type));
  hdr.u16(0);
  hdr.u32(static_cast<std::uint32_t>(length));
  // CRC over type, flags, length, payload.
  std::uint32_t c = crc32(std::span(hdr.data()).subspan(4, 8));
  c = crc32(head, c);
  for (const FramePlane& p : planes) c = crc32({p.data, p.bytesUsed}, c);
  hdr.u32(c);

  std::vector<iovec> iov;
  iov.reserve(2 + planes.size());
  iov.push_back({hdr.data().data(), hdr.data().size()});
  iov.push_back({const_cast<std::uint8_t*>(head.data()), head.size()});
  for (const FramePlane& p : planes) iov.push_back({const_cast<std::uint8_t*>(p.data), p.bytesUsed});
  if (Status s = sink_->append(iov); !s) {
    const bool full = sink_->lastErrno() == ENOSPC || sink_->lastErrno() == EDQUOT;
    state_ = full ? WriterState::DiskFull : WriterState::Failed;
    stateMessage_ = s.error().message + "; the recording is valid up to record " + std::to_string(records_);
    return makeError(stateMessage_);
  }
  ++records_;
  if (syncDue()) return sync();
  return {};
}

Status RecordingWriter::writeMetadata(std::string_view json) {
  return append(RecordType::Metadata, {reinterpret_cast<const std::uint8_t*>(json.data()), json.size()}, {},
                std::nullopt);
}

Status RecordingWriter::writeFrame(const FrameInfo& info, std::span<const FramePlane> planes) {
  if (planes.empty() || planes.size() > 3)
    return makeError(sink_->name() + ": frame of " + info.stream + " has " + std::to_string(planes.size()) + " planes");
  for (const FramePlane& p : planes)
    if (p.data == nullptr && p.bytesUsed != 0) return makeError(sink_->name() + ": frame plane without data");
  scratch_.data().clear();
  encodeFrameHeader(info, planes, scratch_);
  return append(RecordType::Frame, scratch_.data(), planes, info.stamp);
}

Status RecordingWriter::writeImu(const ImuSample& s) {
  scratch_.data().clear();
  encodeImu(s, scratch_);
  return append(RecordType::Imu, scratch_.data(), {}, s.stamp);
}

Status RecordingWriter::writeGpio(const GpioEvent& e) {
  scratch_.data().clear();
  encodeGpio(e, scratch_);
  return append(RecordType::Gpio, scratch_.data(), {}, e.stamp);
}

Status RecordingWriter::writeEvent(const StreamEvent& e) {
  scratch_.data().clear();
  encodeEvent(e, scratch_);
  return append(RecordType::Event, scratch_.data(), {}, std::nullopt);
}

}  // namespace facelight::drivers::recording
