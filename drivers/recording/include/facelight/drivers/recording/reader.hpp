#pragma once
// Reads a recording: maps the file (or borrows bytes, for the fuzzer), checks the header, and indexes every whole
// record, verifying its CRC. A truncated file is read up to its last whole record with a message saying where it
// ends; a record whose checksum or sync marker is wrong is either an error (strict) or skipped and listed with
// its byte offset and record index (tolerant, the default: a corrupt frame is counted and skipped, nothing else is
// lost). Decoding a payload checks every field against the record's length.
//
// Memory: open() reads the file on demand. It indexes by streaming through the file with pread() into a bounded
// buffer (1 MiB) — every record's header and CRC checked there, as documented — and not through the map, so after
// open no page of the mapping is resident: the map's pages come in only as payloads are read (payload(), frame(),
// ...), and releasePages() drops them again once a record has been consumed, so a replay walking an hour-long file
// keeps its RSS bounded (the page cache, which the kernel reclaims, is not the process's). Verifying at open rather
// than when a payload is first read keeps the index exactly what the damage rules need (a corrupt record listed
// and skipped, re-synchronisation on the next record whose CRC checks, strict mode's error, all at open) at the cost
// of reading the file once at open, as before. After open, only frames' plane bytes are ever read through the map:
// imu(), gpio(), event(), metadata(), streams() and frame()'s fields are read with pread (frame() returns plane
// views into the map without reading them), so indexing a replay touches no page either. fromBytes() reads the
// borrowed bytes in place, the same way.
//
// Threads: after open, every const member may be called from any thread.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/drivers/recording/format.hpp"

namespace facelight::drivers::recording {

struct RecordRef {
  std::uint64_t offset = 0;  ///< of the record header in the file
  std::uint64_t index = 0;   ///< position among all records, counting skipped ones
  RecordType type = RecordType::Metadata;
  std::uint16_t flags = 0;
  std::uint32_t length = 0;
  [[nodiscard]] std::uint64_t payloadOffset() const { return offset + kRecordHeaderSize; }
};

struct ReadProblem {
  std::uint64_t offset = 0;
  std::uint64_t index = 0;
  std::string message;  ///< complete: names the file, the offset and the record index
};

struct ReaderOptions {
  bool strict = false;  ///< a corrupt record is an error instead of a skipped, listed problem
};

class RecordingReader {
 public:
  [[nodiscard]] static Result<std::shared_ptr<const RecordingReader>> open(const std::string& path,
                                                                           ReaderOptions options = {});
  /// Borrows `bytes` (they must outlive the reader). `name` appears in messages.
  [[nodiscard]] static Result<std::shared_ptr<const RecordingReader>> fromBytes(std::span<const std::uint8_t> bytes,
                                                                                std::string name,
                                                                                ReaderOptions options = {});
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] std::uint16_t versionMinor() const { return minor_; }
  /// Set when the file is of a newer minor version than this reader's: it is read by this reader's rules (the
  /// versioning rule of docs/recording-format.md), and this says so and what that left out (records of types it does
  /// not know, skipped; flags it does not know, ignored), for the tools to show. In a file of this reader's minor
  /// version or older, such records are not the format's: listed in problems() (strict: an error).
  [[nodiscard]] const std::optional<std::string>& versionNote() const { return versionNote_; }
  [[nodiscard]] const std::vector<RecordRef>& records() const { return records_; }
  /// Records of one type, in file order (indices into records()).
  [[nodiscard]] std::vector<std::size_t> recordsOfType(RecordType t) const;
  [[nodiscard]] std::span<const std::uint8_t> payload(const RecordRef& r) const;
  /// The first `n` bytes of the record's payload (at most its length) without reading the map: a file's by pread
  /// into `buf`, borrowed bytes in place. An error names the record when the file cannot be read.
  [[nodiscard]] Result<std::span<const std::uint8_t>> head(const RecordRef& r, std::size_t n,
                                                           std::vector<std::uint8_t>& buf) const;
  /// Drops the record's pages of the mapping from this process's memory (madvise MADV_DONTNEED on the record's byte
  /// range rounded out to whole pages; nothing for borrowed bytes). Safe at any time: the mapping is of a file,
  /// read-only, so a page touched again — a neighbour sharing an edge page, a frame still held, a loop's next lap —
  /// is read back from the page cache (or the disk) with the same bytes. Call it once a record has been consumed.
  void releasePages(const RecordRef& r) const;
  /// Set when the file ended inside a record: says where, and how many whole records were read.
  [[nodiscard]] const std::optional<std::string>& truncation() const { return truncation_; }
  [[nodiscard]] const std::vector<ReadProblem>& problems() const { return problems_; }
  [[nodiscard]] std::uint64_t fileSize() const { return bytes_.size(); }

  [[nodiscard]] Result<FrameRecordView> frame(const RecordRef& r) const;
  [[nodiscard]] Result<ImuSample> imu(const RecordRef& r) const;
  [[nodiscard]] Result<GpioEvent> gpio(const RecordRef& r) const;
  [[nodiscard]] Result<StreamEvent> event(const RecordRef& r) const;
  /// The first metadata record's JSON text, if any.
  [[nodiscard]] std::optional<std::string> metadata() const;
  /// The frame streams present ("front", "back"), in order of first appearance.
  [[nodiscard]] std::vector<std::string> streams() const;

 private:
  RecordingReader() = default;
  Status index(ReaderOptions options, int fd);  ///< fd: read through pread (open), or -1: the borrowed bytes
  [[nodiscard]] std::string where(const RecordRef& r) const;
  std::string name_;
  std::span<const std::uint8_t> bytes_;
  int fd_ = -1;  ///< open()'s file, kept for pread (the accessors that return values never read the map)
  void* map_ = nullptr;
  std::size_t mapLength_ = 0;
  std::uint16_t minor_ = 0;
  std::vector<RecordRef> records_;
  std::optional<std::string> truncation_;
  std::optional<std::string> versionNote_;
  std::vector<ReadProblem> problems_;
};

}  // namespace facelight::drivers::recording
