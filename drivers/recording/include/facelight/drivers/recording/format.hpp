#pragma once
// The facelight recording format, version 1 (documented in docs/recording-format.md).
//
//   file   = FileHeader Record*
//   header = "FLRECORD" (8) | u16 major | u16 minor | u32 crc32(first 12 bytes)             16 bytes
//   record = u32 sync "FLR1" | u16 type | u16 flags | u32 length | u32 crc32 | payload      16 + length bytes
//
// All integers little-endian, doubles IEEE-754 binary64 little-endian. The CRC-32 (zlib/IEEE 802.3) covers
// type, flags, length and the payload. Records are only ever appended, each with one write, so a crash loses at most
// the record being written, and a power cut what was written since the writer's last fdatasync (writer.hpp); a
// reader stops at the last whole record of a truncated file.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"
#include "facelight/drivers/frame_source.hpp"

namespace facelight::drivers::recording {

inline constexpr char kFileMagic[8] = {'F', 'L', 'R', 'E', 'C', 'O', 'R', 'D'};
inline constexpr std::uint16_t kVersionMajor = 1;  ///< readers refuse other majors
inline constexpr std::uint16_t kVersionMinor = 0;  ///< readers accept any minor (new record types are skipped)
inline constexpr std::size_t kFileHeaderSize = 16;
inline constexpr std::uint32_t kRecordSync = 0x31524c46u;  ///< "FLR1" as bytes F L R 1
inline constexpr std::size_t kRecordHeaderSize = 16;
inline constexpr std::uint32_t kMaxRecordPayload = 256u << 20;  ///< 256 MiB; a larger length is corruption
/// A record stamped beyond ±kMaxStampNs (±146 years) does not decode: no CLOCK_MONOTONIC gives such a stamp, and
/// within the range the difference of any two stamps fits in an i64 (INT64_MIN from a crafted file overflowed).
inline constexpr std::int64_t kMaxStampNs = (std::int64_t{1} << 62) - 1;

enum class RecordType : std::uint16_t {
  Metadata = 1,  ///< session metadata, UTF-8 JSON text (board, intrinsics, extrinsics, site)
  Frame = 2,     ///< one camera frame as the device delivered it
  Imu = 3,       ///< one ImuSample
  Gpio = 4,      ///< one GpioEvent
  Event = 5,     ///< one SourceEvent of a stream (dropped, stall, disconnect...)
};
[[nodiscard]] std::string_view toString(RecordType t);

[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t seed = 0);

// ---- little-endian encoding ----------------------------------------------------------------------------------

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v);
  void u32(std::uint32_t v);
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void u64(std::uint64_t v);
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v);
  void bytes(std::span<const std::uint8_t> b);
  void str16(std::string_view s);  ///< u16 length + bytes (truncated at 65535)
  void str32(std::string_view s);  ///< u32 length + bytes
  [[nodiscard]] const std::vector<std::uint8_t>& data() const { return out_; }
  std::vector<std::uint8_t>& data() { return out_; }

 private:
  std::vector<std::uint8_t> out_;
};

/// Reads a payload; every read is bounds-checked and a failure names the field and the byte offset in the file.
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::uint64_t fileOffset) : b_(bytes), base_(fileOffset) {}
  [[nodiscard]] bool u8(std::uint8_t& v, const char* field);
  [[nodiscard]] bool u16(std::uint16_t& v, const char* field);
  [[nodiscard]] bool u32(std::uint32_t& v, const char* field);
  [[nodiscard]] bool i32(std::int32_t& v, const char* field);
  [[nodiscard]] bool i64(std::int64_t& v, const char* field);
  [[nodiscard]] bool f64(double& v, const char* field);
  [[nodiscard]] bool bytes(std::span<const std::uint8_t>& v, std::size_t n, const char* field);
  [[nodiscard]] bool str16(std::string& v, const char* field);
  [[nodiscard]] bool str32(std::string& v, const char* field);
  [[nodiscard]] std::size_t remaining() const { return b_.size() - pos_; }
  [[nodiscard]] std::uint64_t fileOffset() const { return base_ + pos_; }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  bool need(std::size_t n, const char* field);
  std::span<const std::uint8_t> b_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
  std::string error_;
};

// ---- record payloads ------------------------------------------------------------------------------------------

/// A frame record decoded without copying: planes point into the recording's bytes.
struct FrameRecordView {
  FrameInfo info;
  std::vector<std::span<const std::uint8_t>> planes;  ///< bytesUsed bytes each
};

/// Encodes everything but the plane bytes (they are appended by the writer without a copy).
void encodeFrameHeader(const FrameInfo& info, std::span<const FramePlane> planes, ByteWriter& w);
/// `head`, if given, is a copy of the payload's first bytes the fields are read from (at least up to the plane data,
/// or the decode fails as a short payload would): the planes then point into `payload` without its bytes being read
/// (the reader decodes a mapped frame so, touching none of its pages).
[[nodiscard]] Result<FrameRecordView> decodeFrame(std::span<const std::uint8_t> payload, std::uint64_t fileOffset,
                                                  std::span<const std::uint8_t> head = {});

void encodeImu(const ImuSample& s, ByteWriter& w);
[[nodiscard]] Result<ImuSample> decodeImu(std::span<const std::uint8_t> payload, std::uint64_t fileOffset);

void encodeGpio(const GpioEvent& e, ByteWriter& w);
[[nodiscard]] Result<GpioEvent> decodeGpio(std::span<const std::uint8_t> payload, std::uint64_t fileOffset);

struct StreamEvent {
  std::string stream;
  SourceEvent event;
};
void encodeEvent(const StreamEvent& e, ByteWriter& w);
[[nodiscard]] Result<StreamEvent> decodeEvent(std::span<const std::uint8_t> payload, std::uint64_t fileOffset);

}  // namespace facelight::drivers::recording
