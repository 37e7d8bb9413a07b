#include "facelight/drivers/recording/format.hpp"

#include <zlib.h>

#include <bit>
#include <cstring>
#include <limits>
#include <optional>

namespace facelight::drivers::recording {

std::string_view toString(RecordType t) {
  switch (t) {
    case RecordType::Metadata: return "metadata";
    case RecordType::Frame: return "frame";
    case RecordType::Imu: return "imu";
    case RecordType::Gpio: return "gpio";
    case RecordType::Event: return "event";
  }
  return "unknown";
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t seed) {
  // zlib's crc32 takes uInt lengths: feed large spans in pieces.
  uLong c = seed;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - pos, 1u << 30);
    c = ::crc32(c, bytes.data() + pos, static_cast<uInt>(n));
    pos += n;
  }
  return static_cast<std::uint32_t>(c);
}

// ---- ByteWriter ---------------------------------------------------------------------------------------------

void ByteWriter::u16(std::uint16_t v) {
  u8(static_cast<std::uint8_t>(v));
  u8(static_cast<std::uint8_t>(v >> 8));
}
void ByteWriter::u32(std::uint32_t v) {
  for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
}
void ByteWriter::u64(std::uint64_t v) {
  for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
}
void ByteWriter::bytes(std::span<const std::uint8_t> b) {
  const std::size_t at = out_.size();
  out_.resize(at + b.size());
  if (!b.empty()) std::memcpy(out_.data() + at, b.data(), b.size());
}
void ByteWriter::f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
void ByteWriter::str16(std::string_view s) {
  const std::size_t n = std::min<std::size_t>(s.size(), 0xffff);
  u16(static_cast<std::uint16_t>(n));
  bytes({reinterpret_cast<const std::uint8_t*>(s.data()), n});
}
void ByteWriter::str32(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size()));
  bytes({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()});
}

// ---- ByteReader ---------------------------------------------------------------------------------------------

bool ByteReader::need(std::size_t n, const char* field) {
  if (remaining() >= n) return true;
  if (error_.empty())
    error_ = std::string("field '") + field + "' at byte offset " + std::to_string(fileOffset()) + " needs " +
             std::to_string(n) + " bytes, the record has " + std::to_string(remaining()) + " left";
  return false;
}
bool ByteReader::u8(std::uint8_t& v, const char* field) {
  if (!need(1, field)) return false;
  v = b_[pos_++];
  return true;
}
bool ByteReader::u16(std::uint16_t& v, const char* field) {
  if (!need(2, field)) return false;
  v = static_cast<std::uint16_t>(b_[pos_] | (b_[pos_ + 1] << 8));
  pos_ += 2;
  return true;
}
bool ByteReader::u32(std::uint32_t& v, const char* field) {
  if (!need(4, field)) return false;
  v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{b_[pos_ + static_cast<std::size_t>(i)]} << (8 * i);
  pos_ += 4;
  return true;
}
bool ByteReader::i32(std::int32_t& v, const char* field) {
  std::uint32_t u = 0;
  if (!u32(u, field)) return false;
  v = static_cast<std::int32_t>(u);
  return true;
}
bool ByteReader::i64(std::int64_t& v, const char* field) {
  if (!need(8, field)) return false;
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u |= std::uint64_t{b_[pos_ + static_cast<std::size_t>(i)]} << (8 * i);
  pos_ += 8;
  v = static_cast<std::int64_t>(u);
  return true;
}
bool ByteReader::f64(double& v, const char* field) {
  std::int64_t u = 0;
  if (!i64(u, field)) return false;
  v = std::bit_cast<double>(u);
  return true;
}
bool ByteReader::bytes(std::span<const std::uint8_t>& v, std::size_t n, const char* field) {
  if (!need(n, field)) return false;
  v = b_.subspan(pos_, n);
  pos_ += n;
  return true;
}
bool ByteReader::str16(std::string& v, const char* field) {
  std::uint16_t n = 0;
  std::span<const std::uint8_t> b;
  if (!u16(n, field) || !bytes(b, n, field)) return false;
  v.assign(reinterpret_cast<const char*>(b.data()), b.size());
  return true;
}
bool ByteReader::str32(std::string& v, const char* field) {
  std::uint32_t n = 0;
  std::span<const std::uint8_t> b;
  if (!u32(n, field) || !bytes(b, n, field)) return false;
  v.assign(reinterpret_cast<const char*>(b.data()), b.size());
  return true;
}

// ---- frames -------------------------------------------------------------------------------------------------

namespace {
constexpr std::uint8_t kHasExposure = 1, kHasGain = 2, kHasWb = 4, kHasAe = 8, kHasAwb = 16;
constexpr std::uint8_t kMaxPlanes = 3;

Error fieldError(const char* what, const ByteReader& r) { return makeError(std::string(what) + ": " + r.error()); }

std::optional<Error> stampError(const char* record, std::int64_t stamp, std::uint64_t fileOffset) {
  if (stamp >= -kMaxStampNs && stamp <= kMaxStampNs) return std::nullopt;
  return makeError(std::string(record) + ": stamp_ns " + std::to_string(stamp) + " at byte offset " +
                   std::to_string(fileOffset) + " is outside ±" + std::to_string(kMaxStampNs) +
                   " (no CLOCK_MONOTONIC gives it)");
}
}  // namespace

void encodeFrameHeader(const FrameInfo& info, std::span<const FramePlane> planes, ByteWriter& w) {
  w.str16(info.stream);
  w.u32(info.format.fourcc);
  w.u32(static_cast<std::uint32_t>(info.format.width));
  w.u32(static_cast<std::uint32_t>(info.format.height));
  w.i64(info.stamp.sinceEpoch.count());
  w.u32(info.sequence);
  w.u32(info.flags);
  const FrameControls& c = info.controls;
  std::uint8_t mask = 0, bits = 0;
  if (c.exposure_us) mask |= kHasExposure;
  if (c.analogueGain) mask |= kHasGain;
  if (c.whiteBalance_K) mask |= kHasWb;
  if (c.autoExposure) {
    mask |= kHasAe;
    if (*c.autoExposure) bits |= 1;
  }
  if (c.autoWhiteBalance) {
    mask |= kHasAwb;
    if (*c.autoWhiteBalance) bits |= 2;
  }
  w.u8(mask);
  w.u8(bits);
  w.i32(c.exposure_us.value_or(0));
  w.f64(c.analogueGain.value_or(0.0));
  w.i32(c.whiteBalance_K.value_or(0));
  w.u8(static_cast<std::uint8_t>(planes.size()));
  for (std::size_t i = 0; i < planes.size(); ++i) {
    w.u32(planes[i].stride);
    w.u32(i < info.format.planes.size() ? info.format.planes[i].size : static_cast<std::uint32_t>(planes[i].bytesUsed));
    w.u32(static_cast<std::uint32_t>(planes[i].bytesUsed));
  }
}

Result<FrameRecordView> decodeFrame(std::span<const std::uint8_t> payload, std::uint64_t fileOffset,
                                    std::span<const std::uint8_t> head) {
  ByteReader r(head.empty() ? payload : head, fileOffset);
  FrameRecordView v;
  FrameInfo& info = v.info;
  std::uint32_t width = 0, height = 0;
  std::int64_t stamp = 0;
  if (!r.str16(info.stream, "stream") || !r.u32(info.format.fourcc, "fourcc") || !r.u32(width, "width") ||
      !r.u32(height, "height") || !r.i64(stamp, "stamp_ns") || !r.u32(info.sequence, "sequence") ||
      !r.u32(info.flags, "flags"))
    return fieldError("frame record", r);
  if (auto e = stampError("frame record", stamp, fileOffset + 2 + info.stream.size() + 12)) return *e;
  if (width == 0 || height == 0 || width > 16384 || height > 16384)
    return makeError("frame record: size " + std::to_string(width) + "x" + std::to_string(height) +
                     " out of range 1..16384 (record at byte offset " + std::to_string(fileOffset) + ")");
  info.format.width = static_cast<int>(width);
  info.format.height = static_cast<int>(height);
  info.stamp = Timestamp{Duration{stamp}};
  std::uint8_t mask = 0, bits = 0, nplanes = 0;
  std::int32_t exposure = 0, wb = 0;
  double gain = 0;
  if (!r.u8(mask, "controls.mask") || !r.u8(bits, "controls.bits") || !r.i32(exposure, "controls.exposure_us") ||
      !r.f64(gain, "controls.gain") || !r.i32(wb, "controls.whiteBalance_K") || !r.u8(nplanes, "planes"))
    return fieldError("frame record", r);
  if (mask & kHasExposure) info.controls.exposure_us = exposure;
  if (mask & kHasGain) info.controls.analogueGain = gain;
  if (mask & kHasWb) info.controls.whiteBalance_K = wb;
  if (mask & kHasAe) info.controls.autoExposure = (bits & 1) != 0;
  if (mask & kHasAwb) info.controls.autoWhiteBalance = (bits & 2) != 0;
  if (nplanes == 0 || nplanes > kMaxPlanes)
    return makeError("frame record: " + std::to_string(nplanes) + " planes (1.." + std::to_string(kMaxPlanes) +
                     ") at byte offset " + std::to_string(r.fileOffset() - 1));
  std::vector<std::uint32_t> used(nplanes);
  for (std::uint8_t i = 0; i < nplanes; ++i) {
    PlaneLayout p;
    if (!r.u32(p.stride, "plane.stride") || !r.u32(p.size, "plane.size") || !r.u32(used[i], "plane.bytesUsed"))
      return fieldError("frame record", r);
    info.format.planes.push_back(p);
  }
  // The planes are views into the payload itself (the fields may have been read from a copy of its head).
  const std::uint64_t at = r.fileOffset() - fileOffset;
  if (at > payload.size()) return makeError("frame record: its head is longer than its payload");
  ByteReader d(payload.subspan(static_cast<std::size_t>(at)), r.fileOffset());
  for (std::uint8_t i = 0; i < nplanes; ++i) {
    std::span<const std::uint8_t> b;
    if (!d.bytes(b, used[i], "plane.data")) return fieldError("frame record", d);
    v.planes.push_back(b);
  }
  if (d.remaining() != 0)
    return makeError("frame record: " + std::to_string(d.remaining()) + " bytes after the last plane at byte offset " +
                     std::to_string(d.fileOffset()));
  if (!isCompressed(info.format.fourcc)) {
    if (Status s = info.format.validate(); !s)
      return makeError("frame record at byte offset " + std::to_string(fileOffset) + ": " + s.error().message);
    const auto geo = planeGeometry(info.format.fourcc, info.format.width, info.format.height);
    for (std::size_t i = 0; i < geo.size(); ++i) {
      const std::uint64_t need = std::uint64_t{info.format.planes[i].stride} * (geo[i].rows - 1) + geo[i].rowBytes;
      if (used[i] < need)
        return makeError("frame record at byte offset " + std::to_string(fileOffset) + ": plane " + std::to_string(i) +
                         " holds " + std::to_string(used[i]) + " bytes, " + info.format.describe() + " needs " +
                         std::to_string(need));
    }
  }
  return v;
}

// ---- IMU, GPIO, events ------------------------------------------------------------------------------------

namespace {
constexpr std::uint8_t kImuAccel = 1, kImuGyro = 2, kImuMag = 4, kImuGyroSat = 8, kImuAccelSat = 16;
void vec(ByteWriter& w, const Vec3& v) {
  for (int i = 0; i < 3; ++i) w.f64(v[i]);
}
bool vec(ByteReader& r, Vec3& v, const char* field) {
  for (int i = 0; i < 3; ++i)
    if (!r.f64(v[i], field)) return false;
  return true;
}
}  // namespace

void encodeImu(const ImuSample& s, ByteWriter& w) {
  w.i64(s.stamp.sinceEpoch.count());
  std::uint8_t f = 0;
  if (s.hasAccel) f |= kImuAccel;
  if (s.hasGyro) f |= kImuGyro;
  if (s.hasMag) f |= kImuMag;
  if (s.gyroSaturated) f |= kImuGyroSat;
  if (s.accelSaturated) f |= kImuAccelSat;
  w.u8(f);
  vec(w, s.accel_mps2);
  vec(w, s.gyro_radps);
  vec(w, s.mag_uT);
  w.f64(s.temperature_C);
}

Result<ImuSample> decodeImu(std::span<const std::uint8_t> payload, std::uint64_t fileOffset) {
  ByteReader r(payload, fileOffset);
  ImuSample s;
  std::int64_t stamp = 0;
  std::uint8_t f = 0;
  if (!r.i64(stamp, "stamp_ns") || !r.u8(f, "flags") || !vec(r, s.accel_mps2, "accel_mps2") ||
      !vec(r, s.gyro_radps, "gyro_radps") || !vec(r, s.mag_uT, "mag_uT") || !r.f64(s.temperature_C, "temperature_C"))
    return fieldError("imu record", r);
  if (auto e = stampError("imu record", stamp, fileOffset)) return *e;
  s.stamp = Timestamp{Duration{stamp}};
  s.hasAccel = (f & kImuAccel) != 0;
  s.hasGyro = (f & kImuGyro) != 0;
  s.hasMag = (f & kImuMag) != 0;
  s.gyroSaturated = (f & kImuGyroSat) != 0;
  s.accelSaturated = (f & kImuAccelSat) != 0;
  return s;
}

void encodeGpio(const GpioEvent& e, ByteWriter& w) {
  w.i64(e.stamp.sinceEpoch.count());
  w.u8(e.edge == GpioEdge::Rising ? 0 : 1);
  w.str16(e.line);
}

Result<GpioEvent> decodeGpio(std::span<const std::uint8_t> payload, std::uint64_t fileOffset) {
  ByteReader r(payload, fileOffset);
  GpioEvent e;
  std::int64_t stamp = 0;
  std::uint8_t edge = 0;
  if (!r.i64(stamp, "stamp_ns") || !r.u8(edge, "edge") || !r.str16(e.line, "line")) return fieldError("gpio record", r);
  if (auto err = stampError("gpio record", stamp, fileOffset)) return *err;
  if (edge > 1)
    return makeError("gpio record: edge " + std::to_string(edge) +
                     " is neither 0 (rising) nor 1 (falling) at byte offset " + std::to_string(fileOffset + 8));
  e.stamp = Timestamp{Duration{stamp}};
  e.edge = edge == 0 ? GpioEdge::Rising : GpioEdge::Falling;
  return e;
}

void encodeEvent(const StreamEvent& e, ByteWriter& w) {
  w.str16(e.stream);
  w.u8(static_cast<std::uint8_t>(e.event.kind));
  w.i64(e.event.stamp.sinceEpoch.count());
  w.u64(e.event.count);
  w.str32(e.event.detail);
}

Result<StreamEvent> decodeEvent(std::span<const std::uint8_t> payload, std::uint64_t fileOffset) {
  ByteReader r(payload, fileOffset);
  StreamEvent e;
  std::uint8_t kind = 0;
  std::int64_t stamp = 0, count = 0;
  if (!r.str16(e.stream, "stream") || !r.u8(kind, "kind") || !r.i64(stamp, "stamp_ns") || !r.i64(count, "count") ||
      !r.str32(e.event.detail, "detail"))
    return fieldError("event record", r);
  if (auto err = stampError("event record", stamp, fileOffset + 2 + e.stream.size() + 1)) return *err;
  if (kind > static_cast<std::uint8_t>(SourceEventKind::EndOfStream))
    return makeError("event record: unknown kind " + std::to_string(kind) + " at byte offset " +
                     std::to_string(fileOffset));
  e.event.kind = static_cast<SourceEventKind>(kind);
  e.event.stamp = Timestamp{Duration{stamp}};
  e.event.count = static_cast<std::uint64_t>(count);
  return e;
}

}  // namespace facelight::drivers::recording
