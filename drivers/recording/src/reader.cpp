#include "facelight/drivers/recording/reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace facelight::drivers::recording {

namespace {
std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24);
}
std::uint16_t le16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
}  // namespace

Result<std::shared_ptr<const RecordingReader>> RecordingReader::open(const std::string& path, ReaderOptions options) {
  // O_NONBLOCK: a FIFO's open() would wait for a writer (for ever, and with the daemon's signals blocked, beyond
  // SIGTERM); a device's may wait for its hardware. Only a regular file is read, checked on the open descriptor.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return makeError(path + ": cannot open recording: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return makeError(path + ": fstat: " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    const char* kind = S_ISFIFO(st.st_mode)                         ? "a FIFO"
                       : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                       : S_ISDIR(st.st_mode)                        ? "a directory"
                       : S_ISSOCK(st.st_mode)                       ? "a socket"
                                                                    : "a special file";
    return makeError(path + ": not a regular file: " + kind + " (a recording is read from a file)");
  }
  std::shared_ptr<RecordingReader> r(new RecordingReader());
  r->name_ = path;
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size > 0) {
    void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) {
      const int err = errno;
      ::close(fd);
      return makeError(path + ": mmap of " + std::to_string(size) + " bytes: " + std::strerror(err));
    }
    (void)::madvise(m, size, MADV_SEQUENTIAL);
    r->map_ = m;
    r->mapLength_ = size;
    r->bytes_ = {static_cast<const std::uint8_t*>(m), size};
  }
  ::close(fd);
  if (Status s = r->index(options); !s) return s.error();
  return std::shared_ptr<const RecordingReader>(std::move(r));
}

Result<std::shared_ptr<const RecordingReader>> RecordingReader::fromBytes(std::span<const std::uint8_t> bytes,
                                                                          std::string name, ReaderOptions options) {
  std::shared_ptr<RecordingReader> r(new RecordingReader());
  r->name_ = std::move(name);
  r->bytes_ = bytes;
  if (Status s = r->index(options); !s) return s.error();
  return std::shared_ptr<const RecordingReader>(std::move(r));
}

RecordingReader::~RecordingReader() {
  if (map_ != nullptr) ::munmap(map_, mapLength_);
}

Status RecordingReader::index(ReaderOptions options) {
  const std::size_t size = bytes_.size();
  const std::uint8_t* b = bytes_.data();
  if (size < kFileHeaderSize)
    return makeError(name_ + ": not a facelight recording: " + std::to_string(size) + " bytes, the file header needs " +
                     std::to_string(kFileHeaderSize));
  if (std::memcmp(b, kFileMagic, sizeof kFileMagic) != 0)
    return makeError(name_ + ": not a facelight recording: bytes 0..7 are not \"FLRECORD\"");
  const std::uint16_t major = le16(b + 8);
  minor_ = le16(b + 10);
  if (le32(b + 12) != crc32({b, 12}))
    return makeError(name_ + ": file header checksum mismatch at byte offset 12 (header corrupt)");
  if (major != kVersionMajor)
    return makeError(name_ + ": recording format version " + std::to_string(major) + "." + std::to_string(minor_) +
                     " is not supported (this reader reads " + std::to_string(kVersionMajor) + ".x)");

  // A record at `pos` is whole if its header fits, its length is sane, its payload fits and its CRC matches.
  enum class Check { Ok, BadSync, BadLength, Truncated, BadCrc };
  auto check = [&](std::size_t pos) {
    if (size - pos < kRecordHeaderSize) return Check::Truncated;
    if (le32(b + pos) != kRecordSync) return Check::BadSync;
    const std::uint32_t len = le32(b + pos + 8);
    if (len > kMaxRecordPayload) return Check::BadLength;
    if (size - pos - kRecordHeaderSize < len) return Check::Truncated;
    std::uint32_t c = crc32({b + pos + 4, 8});
    c = crc32({b + pos + kRecordHeaderSize, len}, c);
    return c == le32(b + pos + 12) ? Check::Ok : Check::BadCrc;
  };
  // The next whole record after a damaged one (its sync marker, then its CRC, must check).
  auto resync = [&](std::size_t from) -> std::optional<std::size_t> {
    static constexpr std::uint8_t sync[4] = {'F', 'L', 'R', '1'};
    for (std::size_t q = from; q + kRecordHeaderSize <= size; ++q) {
      const auto* hit = std::search(b + q, b + size, sync, sync + 4);
      if (hit == b + size) return std::nullopt;
      q = static_cast<std::size_t>(hit - b);
      if (check(q) == Check::Ok) return q;
    }
    return std::nullopt;
  };

  // A record type or flags this reader does not know: a newer minor's (read by our rules, counted for the note),
  // or, in a file of our minor or older, not the format's at all (a problem, never passed on silently).
  const bool newer = minor_ > kVersionMinor;
  const std::string ours = std::to_string(kVersionMajor) + "." + std::to_string(kVersionMinor);
  std::uint64_t unknownTypes = 0, unknownFlags = 0;
  auto known = [](std::uint16_t t) { return t >= 1 && t <= static_cast<std::uint16_t>(RecordType::Event); };

  std::size_t pos = kFileHeaderSize;
  std::uint64_t idx = 0;
  while (pos < size) {
    const Check c = check(pos);
    if (c == Check::Ok) {
      RecordRef r;
      r.offset = pos;
      r.index = idx++;
      r.type = static_cast<RecordType>(le16(b + pos + 4));
      r.flags = le16(b + pos + 6);
      r.length = le32(b + pos + 8);
      pos += kRecordHeaderSize + r.length;
      const bool typeKnown = known(le16(b + r.offset + 4));
      if (!newer && (!typeKnown || r.flags != 0)) {
        ReadProblem p{r.offset, r.index,
                      name_ + ": record #" + std::to_string(r.index) + " at byte offset " + std::to_string(r.offset) +
                          ": " +
                          (typeKnown ? "flags " + std::to_string(r.flags) + " (version " + ours + " has none)"
                                     : "type " + std::to_string(le16(b + r.offset + 4)) + " is not a version " + ours +
                                           " record type") +
                          " in a version " + ours + " file"};
        if (options.strict) return makeError(p.message);
        p.message += "; skipped";
        problems_.push_back(std::move(p));
        continue;
      }
      if (!typeKnown) ++unknownTypes;
      if (r.flags != 0) ++unknownFlags;
      records_.push_back(r);
      continue;
    }
    const std::optional<std::size_t> next = resync(pos + 1);
    if (c == Check::Truncated && !next) {
      const std::size_t have = size - pos;
      std::string what = have < kRecordHeaderSize
                             ? std::to_string(have) + " of its " + std::to_string(kRecordHeaderSize) + " header bytes"
                             : std::to_string(have - kRecordHeaderSize) + " of its " +
                                   std::to_string(le32(b + pos + 8)) + " payload bytes";
      truncation_ = name_ + ": truncated: the file ends inside record #" + std::to_string(idx) + " at byte offset " +
                    std::to_string(pos) + " (" + what + "); read " + std::to_string(records_.size()) + " whole records";
      break;
    }
    std::string why;
    switch (c) {
      case Check::BadSync: why = "no record sync marker \"FLR1\""; break;
      case Check::BadLength:
        why = "record length " + std::to_string(le32(b + pos + 8)) + " exceeds the " +
              std::to_string(kMaxRecordPayload) + "-byte limit";
        break;
      case Check::BadCrc:
        why = "checksum mismatch (" + std::string(toString(RecordType{le16(b + pos + 4)})) + " record)";
        break;
      case Check::Truncated: why = "record length runs past the end of the file"; break;
      case Check::Ok: break;
    }
    ReadProblem p{pos, idx,
                  name_ + ": record #" + std::to_string(idx) + " at byte offset " + std::to_string(pos) + ": " + why};
    if (options.strict) return makeError(p.message);
    p.message += next ? "; skipped " + std::to_string(*next - pos) + " bytes to the next whole record at byte offset " +
                            std::to_string(*next)
                      : "; no whole record follows";
    problems_.push_back(std::move(p));
    ++idx;
    if (!next) break;
    pos = *next;
  }
  if (newer)
    versionNote_ = name_ + ": recording format " + std::to_string(major) + "." + std::to_string(minor_) +
                   " is newer than this reader's " + ours + ": read by the " + ours + " rules; " +
                   std::to_string(unknownTypes) + " records of types " + ours + " does not know skipped, " +
                   std::to_string(unknownFlags) + " records with flags it does not know (ignored)";
  return {};
}

std::vector<std::size_t> RecordingReader::recordsOfType(RecordType t) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < records_.size(); ++i)
    if (records_[i].type == t) out.push_back(i);
  return out;
}

std::span<const std::uint8_t> RecordingReader::payload(const RecordRef& r) const {
  return bytes_.subspan(r.payloadOffset(), r.length);
}

std::string RecordingReader::where(const RecordRef& r) const {
  return name_ + ": record #" + std::to_string(r.index) + " at byte offset " + std::to_string(r.offset) + ": ";
}

namespace {
/// Checks the record's type, decodes its payload and prefixes any error with where the record is.
template <class T, class Decode>
Result<T> decodeAs(const RecordRef& r, RecordType want, std::span<const std::uint8_t> payload, const std::string& where,
                   Decode decode) {
  if (r.type != want) return makeError(where + "is a " + std::string(toString(r.type)) + " record");
  auto v = decode(payload, r.payloadOffset());
  if (!v) return makeError(where + v.error().message);
  return v;
}
}  // namespace

Result<FrameRecordView> RecordingReader::frame(const RecordRef& r) const {
  return decodeAs<FrameRecordView>(r, RecordType::Frame, payload(r), where(r), decodeFrame);
}
Result<ImuSample> RecordingReader::imu(const RecordRef& r) const {
  return decodeAs<ImuSample>(r, RecordType::Imu, payload(r), where(r), decodeImu);
}
Result<GpioEvent> RecordingReader::gpio(const RecordRef& r) const {
  return decodeAs<GpioEvent>(r, RecordType::Gpio, payload(r), where(r), decodeGpio);
}
Result<StreamEvent> RecordingReader::event(const RecordRef& r) const {
  return decodeAs<StreamEvent>(r, RecordType::Event, payload(r), where(r), decodeEvent);
}

std::optional<std::string> RecordingReader::metadata() const {
  for (const RecordRef& r : records_)
    if (r.type == RecordType::Metadata) {
      const auto p = payload(r);
      return std::string(reinterpret_cast<const char*>(p.data()), p.size());
    }
  return std::nullopt;
}

std::vector<std::string> RecordingReader::streams() const {
  std::vector<std::string> out;
  for (const RecordRef& r : records_) {
    if (r.type != RecordType::Frame) continue;
    ByteReader br(payload(r), r.payloadOffset());
    std::string s;
    if (br.str16(s, "stream") && std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

}  // namespace facelight::drivers::recording
