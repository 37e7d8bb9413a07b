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

/// What the indexer reads the file through: the borrowed bytes themselves, or the file by pread() into a bounded
/// buffer, never through the map (so indexing leaves the mapping untouched: no page of it becomes resident until a
/// record's payload is asked for). Sequential reads are served from the buffer, refilled kWindow bytes at a time.
class Window {
 public:
  static constexpr std::size_t kWindow = std::size_t{1} << 20;
  explicit Window(std::span<const std::uint8_t> bytes) : bytes_(bytes), size_(bytes.size()) {}
  Window(int fd, std::size_t size, const std::string& name) : fd_(fd), size_(size), name_(&name) {}

  /// Bytes [off, off + n) of the file (n <= kWindow, off + n <= size), valid until the next call; nullptr on a read
  /// error (then error() says which).
  const std::uint8_t* get(std::size_t off, std::size_t n) {
    if (fd_ < 0) return bytes_.data() + off;
    if (off >= start_ && off + n <= start_ + buf_.size()) return buf_.data() + (off - start_);
    const std::size_t len = std::min(std::max(n, kWindow), size_ - off);
    buf_.resize(len);
    std::size_t got = 0;
    while (got < len) {
      const ssize_t r = ::pread(fd_, buf_.data() + got, len - got, static_cast<off_t>(off + got));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        error_ = *name_ + ": cannot read the recording at byte offset " + std::to_string(off + got) + ": " +
                 (r < 0 ? std::strerror(errno) : "the file is shorter than when it was opened");
        buf_.clear();
        return nullptr;
      }
      got += static_cast<std::size_t>(r);
    }
    start_ = off;
    return buf_.data();
  }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  std::span<const std::uint8_t> bytes_;
  int fd_ = -1;
  std::size_t size_;
  const std::string* name_ = nullptr;
  std::vector<std::uint8_t> buf_;
  std::size_t start_ = 0;
  std::string error_;
};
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
    (void)::madvise(m, size, MADV_SEQUENTIAL);  // a hint for the faults on frames' planes; nothing is read here
    r->map_ = m;
    r->mapLength_ = size;
    r->bytes_ = {static_cast<const std::uint8_t*>(m), size};
  }
  // Indexed through pread, not the map (reader.hpp): the kernel may read ahead for it; the map stays untouched.
  (void)::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
  r->fd_ = fd;  // the reader owns it from here (closed by its destructor)
  if (Status s = r->index(options, fd); !s) return s.error();
  return std::shared_ptr<const RecordingReader>(std::move(r));
}

Result<std::shared_ptr<const RecordingReader>> RecordingReader::fromBytes(std::span<const std::uint8_t> bytes,
                                                                          std::string name, ReaderOptions options) {
  std::shared_ptr<RecordingReader> r(new RecordingReader());
  r->name_ = std::move(name);
  r->bytes_ = bytes;
  if (Status s = r->index(options, -1); !s) return s.error();
  return std::shared_ptr<const RecordingReader>(std::move(r));
}

RecordingReader::~RecordingReader() {
  if (map_ != nullptr) ::munmap(map_, mapLength_);
  if (fd_ >= 0) ::close(fd_);
}

Status RecordingReader::index(ReaderOptions options, int fd) {
  const std::size_t size = bytes_.size();
  // Two windows: one for the records' headers and payloads, one for the scan for the next sync marker after damage.
  Window win = fd >= 0 ? Window(fd, size, name_) : Window(bytes_);
  Window scan = fd >= 0 ? Window(fd, size, name_) : Window(bytes_);
  if (size < kFileHeaderSize)
    return makeError(name_ + ": not a facelight recording: " + std::to_string(size) + " bytes, the file header needs " +
                     std::to_string(kFileHeaderSize));
  const std::uint8_t* b = win.get(0, kFileHeaderSize);
  if (b == nullptr) return makeError(win.error());
  if (std::memcmp(b, kFileMagic, sizeof kFileMagic) != 0)
    return makeError(name_ + ": not a facelight recording: bytes 0..7 are not \"FLRECORD\"");
  const std::uint16_t major = le16(b + 8);
  minor_ = le16(b + 10);
  if (le32(b + 12) != crc32({b, 12}))
    return makeError(name_ + ": file header checksum mismatch at byte offset 12 (header corrupt)");
  if (major != kVersionMajor)
    return makeError(name_ + ": recording format version " + std::to_string(major) + "." + std::to_string(minor_) +
                     " is not supported (this reader reads " + std::to_string(kVersionMajor) + ".x)");

  // A record at `pos` is whole if its header fits, its length is sane, its payload fits and its CRC matches. The CRC
  // is computed over the payload a window at a time. Io: the file could not be read (win.error() says why).
  enum class Check { Ok, BadSync, BadLength, Truncated, BadCrc, Io };
  struct Header {
    std::uint32_t sync = 0, length = 0, crc = 0;
    std::uint16_t type = 0, flags = 0;
  };
  auto header = [&](std::size_t pos, Header& h) {
    const std::uint8_t* p = win.get(pos, kRecordHeaderSize);
    if (p == nullptr) return false;
    h = {le32(p), le32(p + 8), le32(p + 12), le16(p + 4), le16(p + 6)};
    return true;
  };
  // `h`: what the header says (left as it was for a record cut inside its header).
  auto check = [&](std::size_t pos, Header& h) {
    if (size - pos < kRecordHeaderSize) return Check::Truncated;
    if (!header(pos, h)) return Check::Io;
    if (h.sync != kRecordSync) return Check::BadSync;
    if (h.length > kMaxRecordPayload) return Check::BadLength;
    if (size - pos - kRecordHeaderSize < h.length) return Check::Truncated;
    std::uint32_t c = crc32({win.get(pos + 4, 8), 8});  // still in the window the header was read into
    for (std::size_t done = 0; done < h.length;) {
      const std::size_t n = std::min<std::size_t>(Window::kWindow, h.length - done);
      const std::uint8_t* p = win.get(pos + kRecordHeaderSize + done, n);
      if (p == nullptr) return Check::Io;
      c = crc32({p, n}, c);
      done += n;
    }
    return c == h.crc ? Check::Ok : Check::BadCrc;
  };
  // The next whole record after a damaged one (its sync marker, then its CRC, must check), or an I/O error.
  bool scanFailed = false;
  auto resync = [&](std::size_t from) -> std::optional<std::size_t> {
    static constexpr std::uint8_t sync[4] = {'F', 'L', 'R', '1'};
    std::size_t q = from;
    while (q + kRecordHeaderSize <= size) {
      const std::size_t n = std::min(Window::kWindow, size - q);
      const std::uint8_t* p = scan.get(q, n);
      if (p == nullptr) {
        scanFailed = true;
        return std::nullopt;
      }
      const std::uint8_t* hit = std::search(p, p + n, sync, sync + 4);
      if (hit == p + n) {  // none here; a marker may straddle the window's end
        if (q + n >= size) return std::nullopt;
        q += n - 3;
        continue;
      }
      const std::size_t at = q + static_cast<std::size_t>(hit - p);
      if (at + kRecordHeaderSize > size) return std::nullopt;
      Header h;
      const Check c = check(at, h);
      if (c == Check::Io) {
        scanFailed = true;
        return std::nullopt;
      }
      if (c == Check::Ok) return at;
      q = at + 1;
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
    Header h;
    const Check c = check(pos, h);
    if (c == Check::Io) return makeError(win.error());
    if (c == Check::Ok) {
      RecordRef r;
      r.offset = pos;
      r.index = idx++;
      r.type = static_cast<RecordType>(h.type);
      r.flags = h.flags;
      r.length = h.length;
      pos += kRecordHeaderSize + r.length;
      const bool typeKnown = known(h.type);
      if (!newer && (!typeKnown || r.flags != 0)) {
        ReadProblem p{
            r.offset, r.index,
            name_ + ": record #" + std::to_string(r.index) + " at byte offset " + std::to_string(r.offset) + ": " +
                (typeKnown ? "flags " + std::to_string(r.flags) + " (version " + ours + " has none)"
                           : "type " + std::to_string(h.type) + " is not a version " + ours + " record type") +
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
    if (scanFailed) return makeError(scan.error().empty() ? win.error() : scan.error());
    if (c == Check::Truncated && !next) {
      const std::size_t have = size - pos;
      std::string what =
          have < kRecordHeaderSize
              ? std::to_string(have) + " of its " + std::to_string(kRecordHeaderSize) + " header bytes"
              : std::to_string(have - kRecordHeaderSize) + " of its " + std::to_string(h.length) + " payload bytes";
      truncation_ = name_ + ": truncated: the file ends inside record #" + std::to_string(idx) + " at byte offset " +
                    std::to_string(pos) + " (" + what + "); read " + std::to_string(records_.size()) + " whole records";
      break;
    }
    std::string why;
    switch (c) {
      case Check::BadSync: why = "no record sync marker \"FLR1\""; break;
      case Check::BadLength:
        why = "record length " + std::to_string(h.length) + " exceeds the " + std::to_string(kMaxRecordPayload) +
              "-byte limit";
        break;
      case Check::BadCrc: why = "checksum mismatch (" + std::string(toString(RecordType{h.type})) + " record)"; break;
      case Check::Truncated: why = "record length runs past the end of the file"; break;
      case Check::Ok:
      case Check::Io: break;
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

void RecordingReader::releasePages(const RecordRef& r) const {
  if (map_ == nullptr) return;
  // Rounded out to the kernel's fault-around block (64 KiB: a fault maps the cached pages of the aligned block around
  // it, so reading a record maps the ends of its neighbours too), not just to pages: otherwise a walk that releases
  // each record leaves ~7 pages of every one behind, mapped while reading the next.
  static const std::size_t block = std::max<std::size_t>(static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)), 64 << 10);
  const std::size_t begin = std::min<std::size_t>(r.offset, mapLength_) / block * block;
  const std::size_t end = std::min<std::size_t>(mapLength_, (r.payloadOffset() + r.length + block - 1) / block * block);
  if (end > begin) (void)::madvise(static_cast<std::uint8_t*>(map_) + begin, end - begin, MADV_DONTNEED);
}

std::string RecordingReader::where(const RecordRef& r) const {
  return name_ + ": record #" + std::to_string(r.index) + " at byte offset " + std::to_string(r.offset) + ": ";
}

Result<std::span<const std::uint8_t>> RecordingReader::head(const RecordRef& r, std::size_t n,
                                                            std::vector<std::uint8_t>& buf) const {
  n = std::min<std::size_t>(n, r.length);
  if (fd_ < 0) return payload(r).first(n);
  buf.resize(n);
  for (std::size_t got = 0; got < n;) {
    const ssize_t k = ::pread(fd_, buf.data() + got, n - got, static_cast<off_t>(r.payloadOffset() + got));
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0)
      return makeError(where(r) + "cannot read byte offset " + std::to_string(r.payloadOffset() + got) + ": " +
                       (k < 0 ? std::strerror(errno) : "the file is shorter than when it was opened"));
    got += static_cast<std::size_t>(k);
  }
  return std::span<const std::uint8_t>(buf);
}

namespace {
/// Checks the record's type, reads its payload (pread for a file, never the map), decodes it and prefixes any error
/// with where the record is.
template <class T, class Decode>
Result<T> decodeAs(const RecordingReader& reader, const RecordRef& r, RecordType want, const std::string& where,
                   Decode decode) {
  if (r.type != want) return makeError(where + "is a " + std::string(toString(r.type)) + " record");
  std::vector<std::uint8_t> buf;
  auto p = reader.head(r, r.length, buf);
  if (!p) return p.error();
  auto v = decode(*p, r.payloadOffset());
  if (!v) return makeError(where + v.error().message);
  return v;
}
/// The longest a frame record's fields can be: the stream name (str16), the fixed fields, three planes' table.
constexpr std::size_t kMaxFrameFields = 2 + 65535 + 47 + 3 * 12;
}  // namespace

Result<FrameRecordView> RecordingReader::frame(const RecordRef& r) const {
  if (r.type != RecordType::Frame) return makeError(where(r) + "is a " + std::string(toString(r.type)) + " record");
  if (fd_ < 0) {
    auto v = decodeFrame(payload(r), r.payloadOffset());
    if (!v) return makeError(where(r) + v.error().message);
    return v;
  }
  // The fields from a pread copy of the payload's head; the planes are views into the map, none of it read here.
  std::vector<std::uint8_t> buf;
  for (const std::size_t n : {std::size_t{256}, kMaxFrameFields}) {
    auto h = head(r, n, buf);
    if (!h) return h.error();
    auto v = decodeFrame(payload(r), r.payloadOffset(), *h);
    if (v || h->size() == r.length || n == kMaxFrameFields) {  // decoded, or failed on the whole of its fields
      if (!v) return makeError(where(r) + v.error().message);
      return v;
    }
  }
  return makeError(where(r) + "unreachable");
}
Result<ImuSample> RecordingReader::imu(const RecordRef& r) const {
  return decodeAs<ImuSample>(*this, r, RecordType::Imu, where(r), decodeImu);
}
Result<GpioEvent> RecordingReader::gpio(const RecordRef& r) const {
  return decodeAs<GpioEvent>(*this, r, RecordType::Gpio, where(r), decodeGpio);
}
Result<StreamEvent> RecordingReader::event(const RecordRef& r) const {
  return decodeAs<StreamEvent>(*this, r, RecordType::Event, where(r), decodeEvent);
}

std::optional<std::string> RecordingReader::metadata() const {
  for (const RecordRef& r : records_)
    if (r.type == RecordType::Metadata) {
      std::vector<std::uint8_t> buf;
      const auto p = head(r, r.length, buf);
      if (!p) return std::nullopt;  // unreadable (EIO): as if there were none; the records that follow still read
      return std::string(reinterpret_cast<const char*>(p->data()), p->size());
    }
  return std::nullopt;
}

std::vector<std::string> RecordingReader::streams() const {
  std::vector<std::string> out;
  std::vector<std::uint8_t> buf;
  for (const RecordRef& r : records_) {
    if (r.type != RecordType::Frame) continue;
    auto h = head(r, 2 + 256, buf);
    if (h && h->size() >= 2 && 2u + (h->data()[0] | (h->data()[1] << 8)) > h->size())
      h = head(r, 2u + (h->data()[0] | (h->data()[1] << 8)), buf);
    if (!h) continue;
    ByteReader br(*h, r.payloadOffset());
    std::string s;
    if (br.str16(s, "stream") && std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

}  // namespace facelight::drivers::recording
