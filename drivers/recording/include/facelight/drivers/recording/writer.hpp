#pragma once
// Appends records to a recording. Each record goes out in ONE write of header + payload (writev), so a power cut
// leaves at most a partial last record, which readers drop. A failed or short write (ENOSPC, EIO) is rolled back by
// truncating to the last whole record, and the writer refuses further records with a message; it never throws.
//
// Threads: one thread writes; the recorder serialises its streams onto that thread.
#include <sys/uio.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "facelight/core/result.hpp"
#include "facelight/drivers/recording/format.hpp"

namespace facelight::drivers::recording {

/// Where the bytes go. Real files and test doubles (an injected ENOSPC) implement it.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  /// Writes all of `iov` or fails; on failure the sink's size is back to what it was before the call.
  [[nodiscard]] virtual Status append(std::span<const iovec> iov) = 0;
  [[nodiscard]] virtual int lastErrno() const = 0;  ///< errno of the last failed append (ENOSPC = disk full)
  [[nodiscard]] virtual Status sync() = 0;          ///< fdatasync
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  [[nodiscard]] virtual std::string name() const = 0;
};

/// A file opened O_CREAT|O_EXCL (never overwrites a recording) or O_TRUNC when `overwrite`.
[[nodiscard]] Result<std::unique_ptr<ByteSink>> openFileSink(const std::string& path, bool overwrite = false);

struct WriterLimits {
  std::uint64_t maxBytes = 0;               ///< 0 = no limit; a record that would pass it is refused
  std::chrono::nanoseconds maxDuration{0};  ///< 0 = no limit; sensor time since the first stamped record
  std::uint32_t syncEveryRecords = 0;       ///< fdatasync after this many records (0 = never; the OS decides)
};

enum class WriterState : std::uint8_t {
  Open,
  LimitReached,  ///< size or duration limit: the file is complete and valid
  DiskFull,      ///< ENOSPC/EDQUOT: the file is valid up to its last whole record
  Failed,        ///< another I/O error
};
[[nodiscard]] std::string_view toString(WriterState s);

class RecordingWriter {
 public:
  /// Writes the file header. The sink must be empty.
  [[nodiscard]] static Result<std::unique_ptr<RecordingWriter>> create(std::unique_ptr<ByteSink> sink,
                                                                       WriterLimits limits = {});

  [[nodiscard]] Status writeMetadata(std::string_view json);
  [[nodiscard]] Status writeFrame(const FrameInfo& info, std::span<const FramePlane> planes);
  [[nodiscard]] Status writeFrame(const Frame& frame) { return writeFrame(frame.info(), frame.planes()); }
  [[nodiscard]] Status writeImu(const ImuSample& s);
  [[nodiscard]] Status writeGpio(const GpioEvent& e);
  [[nodiscard]] Status writeEvent(const StreamEvent& e);
  [[nodiscard]] Status sync() { return sink_->sync(); }

  [[nodiscard]] WriterState state() const { return state_; }
  [[nodiscard]] const std::string& stateMessage() const { return stateMessage_; }
  [[nodiscard]] std::uint64_t bytesWritten() const { return sink_->size(); }
  [[nodiscard]] std::uint64_t recordsWritten() const { return records_; }

 private:
  RecordingWriter(std::unique_ptr<ByteSink> sink, WriterLimits limits) : sink_(std::move(sink)), limits_(limits) {}
  Status append(RecordType type, std::span<const std::uint8_t> head, std::span<const FramePlane> planes,
                std::optional<Timestamp> stamp);
  std::unique_ptr<ByteSink> sink_;
  WriterLimits limits_;
  WriterState state_ = WriterState::Open;
  std::string stateMessage_;
  std::uint64_t records_ = 0;
  std::optional<Timestamp> firstStamp_;
  ByteWriter scratch_;
};

}  // namespace facelight::drivers::recording
