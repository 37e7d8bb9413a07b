#pragma once
// Appends records to a recording. Each record goes out in ONE write of header + payload (writev), so a crash of the
// process leaves at most a partial last record, which readers drop (a power cut: see Durability below). A failed or
// short write (ENOSPC, EIO) is rolled back by truncating to the last whole record, and the writer refuses further
// records with a message; it never throws.
//
// Durability: the writer fdatasyncs at a bounded interval — once `syncInterval` of wall time (CLOCK_MONOTONIC, 1 s by
// default) has passed since the last sync, or `syncEveryBytes` (64 MiB) have been written since it, whichever comes
// first, checked after each record — and at close() (and, best effort, in the destructor). durableBytes() is the
// file length the last successful sync made durable: a power cut keeps at least that prefix, i.e. loses at most the
// records of the last interval. The interval is on the wall clock, not on the records' stamps: a power cut happens in
// wall time, and stamps are what the device said (a stuck or jumping device clock, a fast replay being re-recorded,
// records without stamps) — the byte bound still holds whatever the clock does. A failing fdatasync (EIO, ENOSPC) is
// reported like a failing write: the call that triggered it returns the error, the state becomes failed / disk-full
// with a message saying what is known durable, and further records are refused (after a failed fdatasync Linux may
// have dropped the dirty pages, so a retry proves nothing).
//
// Threads: one thread writes; the recorder serialises its streams onto that thread.
#include <sys/uio.h>

#include <chrono>
#include <cstdint>
#include <functional>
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
  /// Makes what was appended durable (a file: fdatasync; the first sync of a new file also fsyncs its directory so
  /// its name survives a power cut). Memory and null sinks do nothing. On failure lastErrno() says why.
  [[nodiscard]] virtual Status sync() = 0;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  [[nodiscard]] virtual std::string name() const = 0;
};

/// A file opened O_CREAT|O_EXCL (never overwrites a recording) or O_TRUNC when `overwrite`.
[[nodiscard]] Result<std::unique_ptr<ByteSink>> openFileSink(const std::string& path, bool overwrite = false);

struct WriterLimits {
  std::uint64_t maxBytes = 0;               ///< 0 = no limit; a record that would pass it is refused
  std::chrono::nanoseconds maxDuration{0};  ///< 0 = no limit; sensor time since the first stamped record
  std::uint32_t syncEveryRecords = 0;       ///< also fdatasync after every this many records (0 = not by count)
  /// fdatasync once this much wall time has passed since the last sync (0 = not by time).
  std::chrono::nanoseconds syncInterval = std::chrono::seconds(1);
  std::uint64_t syncEveryBytes = std::uint64_t{64} << 20;  ///< fdatasync once this many bytes are unsynced (0 = not)
  std::function<Timestamp()> clock =
      {};  ///< the wall clock for syncInterval; empty = CLOCK_MONOTONIC (tests inject one)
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
  /// fdatasync now (nothing to do if nothing was written since the last). A failure is the writer's failure (above).
  [[nodiscard]] Status sync();
  /// The final sync: after it records are refused ("closed"). Its error is the last word on the file's durability.
  [[nodiscard]] Status close();
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  [[nodiscard]] WriterState state() const { return state_; }
  [[nodiscard]] const std::string& stateMessage() const { return stateMessage_; }
  [[nodiscard]] std::uint64_t bytesWritten() const { return sink_->size(); }
  [[nodiscard]] std::uint64_t recordsWritten() const { return records_; }
  /// The file length made durable by the last successful sync (0 before the first): a power cut keeps this prefix.
  [[nodiscard]] std::uint64_t durableBytes() const { return durableBytes_; }
  [[nodiscard]] std::uint64_t durableRecords() const { return durableRecords_; }  ///< whole records in that prefix
  [[nodiscard]] std::uint64_t syncs() const { return syncs_; }                    ///< successful fdatasyncs so far

 private:
  RecordingWriter(std::unique_ptr<ByteSink> sink, WriterLimits limits);
  Status append(RecordType type, std::span<const std::uint8_t> head, std::span<const FramePlane> planes,
                std::optional<Timestamp> stamp);
  [[nodiscard]] Timestamp now() const;
  [[nodiscard]] bool syncDue() const;
  std::unique_ptr<ByteSink> sink_;
  WriterLimits limits_;
  WriterState state_ = WriterState::Open;
  std::string stateMessage_;
  std::uint64_t records_ = 0;
  std::uint64_t durableBytes_ = 0;
  std::uint64_t durableRecords_ = 0;
  std::uint64_t syncs_ = 0;
  Timestamp lastSync_{};
  bool syncFailed_ = false;
  bool closed_ = false;
  std::optional<Timestamp> firstStamp_;
  ByteWriter scratch_;
};

}  // namespace facelight::drivers::recording
