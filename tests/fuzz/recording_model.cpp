#include "recording_model.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>

#include "facelight/drivers/recording/format.hpp"
#include "facelight/drivers/recording/synthetic.hpp"

namespace facelight::fuzz {

using namespace drivers;
using namespace drivers::recording;

namespace {

// ---- random choices ---------------------------------------------------------------------------------------------

std::size_t below(std::mt19937_64& rng, std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); }
bool oneIn(std::mt19937_64& rng, std::size_t n) { return below(rng, n) == 0; }

std::int64_t mutateI64(std::int64_t v, std::mt19937_64& rng, std::int64_t neighbour) {
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min(),
                         kMax = std::numeric_limits<std::int64_t>::max();
  const std::uint64_t u = static_cast<std::uint64_t>(v);
  switch (below(rng, 16)) {
    case 0: return kMin;
    case 1: return kMax;
    case 2: return 0;
    case 3: return -1;
    case 4: return kMaxStampNs;
    case 5: return kMaxStampNs + 1;
    case 6: return -kMaxStampNs;
    case 7: return -kMaxStampNs - 1;
    case 8: return static_cast<std::int64_t>(u + 1 + below(rng, 1000));  // a little later
    case 9: return static_cast<std::int64_t>(u - 1 - below(rng, 1000));  // a little earlier: reordered
    case 10: return static_cast<std::int64_t>(0 - u);                    // negated
    case 11: return neighbour;                                           // the same as another record
    case 12: return static_cast<std::int64_t>(static_cast<std::uint64_t>(neighbour) - 1);  // just before another
    case 13: return static_cast<std::int64_t>(u + (std::uint64_t{1} << below(rng, 63)));   // a far jump
    case 14: return static_cast<std::int64_t>(rng());
    default: return static_cast<std::int64_t>(u ^ (std::uint64_t{1} << below(rng, 64)));
  }
}

std::uint32_t mutateU32(std::uint32_t v, std::mt19937_64& rng) {
  static constexpr std::uint32_t kInteresting[] = {0,     1,     2,          3,          4,          15,
                                                   16,    255,   256,        16383,      16384,      16385,
                                                   65535, 65536, 0x7fffffff, 0x80000000, 0xfffffffe, 0xffffffff};
  switch (below(rng, 8)) {
    case 0:
    case 1: return kInteresting[below(rng, std::size(kInteresting))];
    case 2: return v + 1;
    case 3: return v - 1;
    case 4: return v * 2;
    case 5: return v / 2;
    case 6: return static_cast<std::uint32_t>(rng());
    default: return v ^ (1u << below(rng, 32));
  }
}

std::uint64_t mutateDoubleBits(std::uint64_t bits, std::mt19937_64& rng) {
  static constexpr double kInteresting[] = {0.0,
                                            -0.0,
                                            1.0,
                                            -1.0,
                                            9.81,
                                            1e300,
                                            -1e300,
                                            std::numeric_limits<double>::max(),
                                            std::numeric_limits<double>::lowest(),
                                            std::numeric_limits<double>::denorm_min(),
                                            std::numeric_limits<double>::infinity(),
                                            -std::numeric_limits<double>::infinity(),
                                            std::numeric_limits<double>::quiet_NaN(),
                                            -std::numeric_limits<double>::quiet_NaN()};
  switch (below(rng, 4)) {
    case 0:
    case 1: return std::bit_cast<std::uint64_t>(kInteresting[below(rng, std::size(kInteresting))]);
    case 2: return rng();
    default: return bits ^ (std::uint64_t{1} << below(rng, 64));
  }
}

std::uint8_t mutateU8(std::uint8_t v, std::mt19937_64& rng) {
  switch (below(rng, 4)) {
    case 0: return static_cast<std::uint8_t>(below(rng, 10));  // the small values kinds and counts take
    case 1: return static_cast<std::uint8_t>(v ^ (1u << below(rng, 8)));
    case 2: return 0xff;
    default: return static_cast<std::uint8_t>(rng());
  }
}

std::string mutateString(const std::string& s, std::mt19937_64& rng) {
  static const std::string kNames[] = {"front", "back", "calibrate", "snapshot", "record", "status", ""};
  switch (below(rng, 10)) {
    case 0: return kNames[below(rng, std::size(kNames))];
    case 1: return "";
    case 2: return std::string("\xff\xfe\xc3(\xed\xa0\x80\xf4\x90\x80\x80", 12);  // invalid UTF-8 of every kind
    case 3: return s + std::string(1, '\0') + "x";                                // an embedded NUL
    case 4: return std::string(below(rng, 3000) + 256, static_cast<char>('a' + below(rng, 26)));  // long
    case 5: return s + s;
    case 6: return s.empty() ? std::string("front") : s.substr(0, below(rng, s.size()));
    case 7: return "{\"\\u0000\": [1e999, \"\\ud800\"]}";
    default: {
      std::string t = s.empty() ? std::string("x") : s;
      t[below(rng, t.size())] = static_cast<char>(rng());
      return t;
    }
  }
}

void mutateBytes(std::vector<std::uint8_t>& b, std::mt19937_64& rng) {
  switch (below(rng, 5)) {
    case 0:
      if (!b.empty()) b[below(rng, b.size())] = static_cast<std::uint8_t>(rng());
      break;
    case 1: b.resize(below(rng, b.size() + 1)); break;
    case 2: b.resize(b.size() + 1 + below(rng, 64), static_cast<std::uint8_t>(rng())); break;
    case 3:
      if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(below(rng, b.size())));
      break;
    default:
      if (b.size() >= 4) {  // a 32-bit field anywhere
        const std::size_t at = below(rng, b.size() - 3);
        std::uint32_t v;
        std::memcpy(&v, b.data() + at, 4);
        v = mutateU32(v, rng);
        std::memcpy(b.data() + at, &v, 4);
      }
  }
}

// ---- payload fields ---------------------------------------------------------------------------------------------

struct PlaneDesc {
  std::uint32_t stride = 0, size = 0, bytesUsed = 0;
};

struct FrameFields {
  std::string stream;
  std::uint32_t fourcc = 0, width = 0, height = 0;
  std::int64_t stamp = 0;
  std::uint32_t sequence = 0, flags = 0;
  std::uint8_t mask = 0, bits = 0;
  std::int32_t exposure = 0;
  std::uint64_t gainBits = 0;
  std::int32_t wb = 0;
  std::uint8_t planeCount = 0;
  std::vector<PlaneDesc> planes;                ///< descriptors written (normally planeCount of them)
  std::vector<std::vector<std::uint8_t>> data;  ///< bytes written per plane (normally bytesUsed each)
  std::vector<std::uint8_t> extra;              ///< after the planes (normally none)
};

struct ImuFields {
  std::int64_t stamp = 0;
  std::uint8_t flags = 0;
  std::uint64_t values[10] = {};  ///< accel, gyro, mag, temperature as IEEE bits
  std::vector<std::uint8_t> extra;
};

struct GpioFields {
  std::int64_t stamp = 0;
  std::uint8_t edge = 0;
  std::string line;
  std::vector<std::uint8_t> extra;
};

struct EventFields {
  std::string stream;
  std::uint8_t kind = 0;
  std::int64_t stamp = 0;
  std::uint64_t count = 0;
  std::string detail;
  std::vector<std::uint8_t> extra;
};

/// Reads fields in order; the first failure sticks (`ok`).
struct FieldReader {
  ByteReader r;
  bool ok = true;
  void u8(std::uint8_t& v) { ok = ok && r.u8(v, "u8"); }
  void u32(std::uint32_t& v) { ok = ok && r.u32(v, "u32"); }
  void i32(std::int32_t& v) { ok = ok && r.i32(v, "i32"); }
  void i64(std::int64_t& v) { ok = ok && r.i64(v, "i64"); }
  void u64(std::uint64_t& v) {
    std::int64_t i = 0;
    i64(i);
    v = static_cast<std::uint64_t>(i);
  }
  void str16(std::string& v) { ok = ok && r.str16(v, "str16"); }
  void str32(std::string& v) { ok = ok && r.str32(v, "str32"); }
};

/// Writes the same fields (format.hpp's ByteWriter).
struct FieldWriter {
  ByteWriter w;
  void u8(const std::uint8_t& v) { w.u8(v); }
  void u32(const std::uint32_t& v) { w.u32(v); }
  void i32(const std::int32_t& v) { w.i32(v); }
  void i64(const std::int64_t& v) { w.i64(v); }
  void u64(const std::uint64_t& v) { w.u64(v); }
  void str16(const std::string& v) { w.str16(v); }
  void str32(const std::string& v) { w.str32(v); }
};

// Each payload's fields once, in the order of docs/recording-format.md, for reading and writing alike. A frame's
// plane descriptors and bytes follow its fields (planes()).
template <class IO, class F>
void fields(IO& io, F& f) {
  if constexpr (std::is_same_v<std::remove_const_t<F>, FrameFields>) {
    io.str16(f.stream);
    io.u32(f.fourcc);
    io.u32(f.width);
    io.u32(f.height);
    io.i64(f.stamp);
    io.u32(f.sequence);
    io.u32(f.flags);
    io.u8(f.mask);
    io.u8(f.bits);
    io.i32(f.exposure);
    io.u64(f.gainBits);
    io.i32(f.wb);
    io.u8(f.planeCount);
  } else if constexpr (std::is_same_v<std::remove_const_t<F>, ImuFields>) {
    io.i64(f.stamp);
    io.u8(f.flags);
    for (auto& v : f.values) io.u64(v);
  } else if constexpr (std::is_same_v<std::remove_const_t<F>, GpioFields>) {
    io.i64(f.stamp);
    io.u8(f.edge);
    io.str16(f.line);
  } else {
    io.str16(f.stream);
    io.u8(f.kind);
    io.i64(f.stamp);
    io.u64(f.count);
    io.str32(f.detail);
  }
}

// The descriptors the plane count declares (reading) or those the fields hold (writing: they may disagree), then
// each plane's bytes (at most what is left, reading).
bool planes(FieldReader& io, FrameFields& f) {
  for (std::uint8_t i = 0; i < f.planeCount && io.ok; ++i) {
    PlaneDesc d;
    io.u32(d.stride);
    io.u32(d.size);
    io.u32(d.bytesUsed);
    f.planes.push_back(d);
  }
  for (const PlaneDesc& d : f.planes) {
    std::span<const std::uint8_t> b;
    io.ok = io.ok && io.r.bytes(b, std::min<std::size_t>(d.bytesUsed, io.r.remaining()), "plane");
    f.data.emplace_back(b.begin(), b.end());
  }
  return io.ok;
}

void planes(FieldWriter& io, const FrameFields& f) {
  for (const PlaneDesc& d : f.planes) {
    io.u32(d.stride);
    io.u32(d.size);
    io.u32(d.bytesUsed);
  }
  for (const auto& d : f.data) io.w.bytes(d);
}

template <class F>
bool parse(std::span<const std::uint8_t> p, F& f) {
  FieldReader io{ByteReader(p, 0)};
  fields(io, f);
  if constexpr (std::is_same_v<F, FrameFields>) planes(io, f);
  if (!io.ok) return false;
  std::span<const std::uint8_t> extra;
  if (!io.r.bytes(extra, io.r.remaining(), "extra")) return false;
  f.extra.assign(extra.begin(), extra.end());
  return true;
}

template <class F>
std::vector<std::uint8_t> write(const F& f) {
  FieldWriter io;
  fields(io, f);
  if constexpr (std::is_same_v<F, FrameFields>) planes(io, f);
  io.w.bytes(f.extra);
  return std::move(io.w.data());
}

// ---- whole records ----------------------------------------------------------------------------------------------

constexpr std::uint16_t kType(RecordType t) { return static_cast<std::uint16_t>(t); }

/// Calls `fn(fields)` on the record's payload parsed as its type's fields and writes them back when it returns
/// true. False when the type has no fields here (metadata, unknown) or the payload does not parse as them.
template <class Fn>
bool withFields(RawRecord& r, Fn&& fn) {
  const auto on = [&]<class F>(F f) {
    if (!parse(r.payload, f)) return false;
    if (fn(f)) r.payload = write(f);
    return true;
  };
  switch (static_cast<RecordType>(r.type)) {
    case RecordType::Frame: return on(FrameFields{});
    case RecordType::Imu: return on(ImuFields{});
    case RecordType::Gpio: return on(GpioFields{});
    case RecordType::Event: return on(EventFields{});
    default: return false;
  }
}

/// The stamp of a record of a stamped type, if its payload parses.
std::optional<std::int64_t> stampOf(const RawRecord& r) {
  std::optional<std::int64_t> stamp;
  RawRecord copy = r;
  (void)withFields(copy, [&](const auto& f) {
    stamp = f.stamp;
    return false;
  });
  return stamp;
}

/// Rewrites the stamp of a stamped record (for the reordering steps).
void setStamp(RawRecord& r, std::int64_t stamp) {
  (void)withFields(r, [&](auto& f) {
    f.stamp = stamp;
    return true;
  });
}

std::int64_t someStamp(const RawRecording& rec, std::mt19937_64& rng) {
  if (rec.records.empty()) return 0;
  return stampOf(rec.records[below(rng, rec.records.size())]).value_or(0);
}

/// A frame that decodes: a raw format through the project's synthetic frames, or MJPEG-like bytes.
std::vector<std::uint8_t> validFrame(std::mt19937_64& rng, const std::string& stream, std::uint32_t sequence,
                                     std::int64_t stamp) {
  static constexpr std::uint32_t kRaw[] = {fourcc::kYuyv, fourcc::kNv12,  fourcc::kNv12M,
                                           fourcc::kGrey, fourcc::kRgb24, fourcc::kBgr24};
  const int width = 2 * static_cast<int>(1 + below(rng, 12)), height = 2 * static_cast<int>(1 + below(rng, 8));
  FrameFormat format;
  if (oneIn(rng, 5)) {
    const std::uint32_t n = static_cast<std::uint32_t>(4 + below(rng, 60));
    format = {oneIn(rng, 2) ? fourcc::kMjpeg : fourcc::kJpeg, width, height, {{0, n + 16}}};
  } else {
    format = rawFormat(kRaw[below(rng, std::size(kRaw))], width, height, static_cast<std::uint32_t>(below(rng, 3) * 2));
  }
  OwnedFrame fr = makeSyntheticFrame(format, stream, sequence, Timestamp{Duration{stamp}});
  if (isCompressed(format.fourcc)) {
    std::vector<std::uint8_t> jpeg(format.planes[0].size - 16, 0x55);
    jpeg[0] = 0xFF;
    jpeg[1] = 0xD8;
    jpeg[jpeg.size() - 2] = 0xFF;
    jpeg[jpeg.size() - 1] = 0xD9;
    fr.planeBytes = {jpeg};
  }
  if (oneIn(rng, 2)) fr.info.controls.exposure_us = static_cast<int>(below(rng, 40000));
  if (oneIn(rng, 2)) fr.info.controls.analogueGain = 1.0 + static_cast<double>(below(rng, 8));
  if (oneIn(rng, 3)) fr.info.controls.autoExposure = oneIn(rng, 2);
  const std::vector<FramePlane> planes = fr.planes();
  ByteWriter w;
  encodeFrameHeader(fr.info, planes, w);
  for (const FramePlane& p : planes) w.bytes({p.data, p.bytesUsed});
  return std::move(w.data());
}

RawRecord makeRecord(RecordType type, std::vector<std::uint8_t> payload) {
  RawRecord r;
  r.sync = kRecordSync;
  r.type = kType(type);
  r.payload = std::move(payload);
  return r;
}

RawRecord newRecord(const RawRecording& rec, std::mt19937_64& rng) {
  const std::int64_t stamp =  // near another record's (wrapping, as the file's own stamps may be anything)
      static_cast<std::int64_t>(static_cast<std::uint64_t>(someStamp(rec, rng)) + below(rng, 40'000'000));
  ByteWriter w;
  switch (below(rng, 6)) {
    case 0:
    case 1:
      return makeRecord(RecordType::Frame, validFrame(rng, oneIn(rng, 2) ? "front" : "back",
                                                      static_cast<std::uint32_t>(below(rng, 8)), stamp));
    case 2: {
      ImuSample s;
      s.stamp = Timestamp{Duration{stamp}};
      s.hasAccel = !oneIn(rng, 4);
      s.hasGyro = !oneIn(rng, 4);
      s.hasMag = oneIn(rng, 2);
      s.accel_mps2 = {0, 0, 9.81};
      s.gyro_radps = {0.01, 0, 0};
      s.mag_uT = {20, 0, -40};
      encodeImu(s, w);
      return makeRecord(RecordType::Imu, std::move(w.data()));
    }
    case 3:
      encodeGpio({Timestamp{Duration{stamp}}, oneIn(rng, 2) ? "snapshot" : "calibrate",
                  oneIn(rng, 2) ? GpioEdge::Rising : GpioEdge::Falling},
                 w);
      return makeRecord(RecordType::Gpio, std::move(w.data()));
    case 4:
      encodeEvent(
          {"front", {static_cast<SourceEventKind>(below(rng, 9)), Timestamp{Duration{stamp}}, below(rng, 4), "fuzz"}},
          w);
      return makeRecord(RecordType::Event, std::move(w.data()));
    default: {
      const std::string_view json = R"({"board":"fuzz","site":{"latitude_deg":37.97}})";
      return makeRecord(RecordType::Metadata, {json.begin(), json.end()});
    }
  }
}

void mutateFields(FrameFields& f, const RawRecording& rec, std::mt19937_64& rng) {
  switch (below(rng, 16)) {
    case 0:
    case 1: f.stamp = mutateI64(f.stamp, rng, someStamp(rec, rng)); break;
    case 2: f.stream = mutateString(f.stream, rng); break;
    case 3: {
      static constexpr std::uint32_t kCodes[] = {fourcc::kYuyv,  fourcc::kMjpeg, fourcc::kJpeg,  fourcc::kNv12,
                                                 fourcc::kNv12M, fourcc::kGrey,  fourcc::kRgb24, fourcc::kBgr24};
      f.fourcc = oneIn(rng, 4) ? mutateU32(f.fourcc, rng) : kCodes[below(rng, std::size(kCodes))];
      break;
    }
    case 4: f.width = mutateU32(f.width, rng); break;
    case 5: f.height = mutateU32(f.height, rng); break;
    case 6: f.sequence = mutateU32(f.sequence, rng); break;
    case 7: f.flags = mutateU32(f.flags, rng); break;
    case 8:
      f.mask = mutateU8(f.mask, rng);
      f.bits = mutateU8(f.bits, rng);
      f.exposure = static_cast<std::int32_t>(mutateU32(static_cast<std::uint32_t>(f.exposure), rng));
      f.wb = static_cast<std::int32_t>(mutateU32(static_cast<std::uint32_t>(f.wb), rng));
      f.gainBits = mutateDoubleBits(f.gainBits, rng);
      break;
    case 9:  // the plane count alone, or the descriptors and data with it
      f.planeCount = mutateU8(f.planeCount, rng);
      if (oneIn(rng, 2) && f.planeCount <= 4) {
        f.planes.resize(f.planeCount, f.planes.empty() ? PlaneDesc{} : f.planes.back());
        f.data.resize(f.planeCount, f.data.empty() ? std::vector<std::uint8_t>{} : f.data.back());
      }
      break;
    case 10:
    case 11:
      if (!f.planes.empty()) {  // one descriptor field; data kept to bytesUsed or not
        PlaneDesc& d = f.planes[below(rng, f.planes.size())];
        const std::size_t i = static_cast<std::size_t>(&d - f.planes.data());
        switch (below(rng, 3)) {
          case 0: d.stride = mutateU32(d.stride, rng); break;
          case 1: d.size = mutateU32(d.size, rng); break;
          default: d.bytesUsed = mutateU32(d.bytesUsed, rng);
        }
        if (i < f.data.size() && d.bytesUsed <= 65536 && !oneIn(rng, 3)) f.data[i].resize(d.bytesUsed, 0x80);
      }
      break;
    case 12:
      if (!f.data.empty()) mutateBytes(f.data[below(rng, f.data.size())], rng);
      break;
    case 13: mutateBytes(f.extra, rng); break;
    case 14: {  // a consistent raw geometry of another size: rows, strides and plane sizes that add up
      FrameFields g;
      if (parse(validFrame(rng, f.stream, f.sequence, f.stamp), g)) f = std::move(g);
      break;
    }
    default:  // width and height swapped (a stride that no longer holds a row)
      std::swap(f.width, f.height);
  }
}

void mutateFields(ImuFields& f, const RawRecording& rec, std::mt19937_64& rng) {
  switch (below(rng, 4)) {
    case 0:
    case 1: f.stamp = mutateI64(f.stamp, rng, someStamp(rec, rng)); break;
    case 2: f.flags = mutateU8(f.flags, rng); break;
    default: {
      std::uint64_t& v = f.values[below(rng, 10)];
      v = mutateDoubleBits(v, rng);
    }
  }
}

void mutateFields(GpioFields& f, const RawRecording& rec, std::mt19937_64& rng) {
  switch (below(rng, 3)) {
    case 0: f.stamp = mutateI64(f.stamp, rng, someStamp(rec, rng)); break;
    case 1: f.edge = mutateU8(f.edge, rng); break;
    default: f.line = mutateString(f.line, rng);
  }
}

void mutateFields(EventFields& f, const RawRecording& rec, std::mt19937_64& rng) {
  switch (below(rng, 5)) {
    case 0: f.stamp = mutateI64(f.stamp, rng, someStamp(rec, rng)); break;
    case 1: f.kind = mutateU8(f.kind, rng); break;
    case 2: f.count = static_cast<std::uint64_t>(mutateI64(static_cast<std::int64_t>(f.count), rng, 0)); break;
    case 3: f.stream = mutateString(f.stream, rng); break;
    default: f.detail = mutateString(f.detail, rng);
  }
}

void mutatePayload(RawRecord& r, const RawRecording& rec, std::mt19937_64& rng) {
  if (oneIn(rng, 12)) return mutateBytes(r.payload, rng);
  if (r.type == kType(RecordType::Metadata)) {
    const std::string text = mutateString(std::string(r.payload.begin(), r.payload.end()), rng);
    r.payload.assign(text.begin(), text.end());
    return;
  }
  const bool fields = withFields(r, [&](auto& f) {
    mutateFields(f, rec, rng);
    if (oneIn(rng, 10)) mutateBytes(f.extra, rng);  // bytes after the fields
    return true;
  });
  if (!fields) mutateBytes(r.payload, rng);
}

void mutateStructure(RawRecording& rec, std::mt19937_64& rng) {
  auto& rs = rec.records;
  const std::size_t n = rs.size();
  switch (below(rng, 9)) {
    case 0:
    case 1: rs.insert(rs.begin() + static_cast<std::ptrdiff_t>(below(rng, n + 1)), newRecord(rec, rng)); break;
    case 2:
      if (n > 0) rs.erase(rs.begin() + static_cast<std::ptrdiff_t>(below(rng, n)));
      break;
    case 3:
      if (n > 0) {
        const RawRecord copy = rs[below(rng, n)];
        rs.insert(rs.begin() + static_cast<std::ptrdiff_t>(below(rng, n + 1)), copy);
      }
      break;
    case 4:
      if (n > 1) std::swap(rs[below(rng, n)], rs[below(rng, n)]);
      break;
    case 5: std::reverse(rs.begin(), rs.end()); break;
    case 6:
      if (n > 1) {  // two records' stamps exchanged (out of order within a stream)
        const std::size_t a = below(rng, n), b = below(rng, n);
        const auto sa = stampOf(rs[a]), sb = stampOf(rs[b]);
        if (sa && sb) {
          setStamp(rs[a], *sb);
          setStamp(rs[b], *sa);
        }
      }
      break;
    case 7:
      if (n > 0) {  // a type or flags from outside the format
        RawRecord& r = rs[below(rng, n)];
        if (oneIn(rng, 2))
          r.type = oneIn(rng, 2) ? static_cast<std::uint16_t>(below(rng, 8)) : static_cast<std::uint16_t>(rng());
        else
          r.flags = oneIn(rng, 2) ? static_cast<std::uint16_t>(1u << below(rng, 16)) : std::uint16_t{0};
      }
      break;
    default: {  // every stamp of the file shifted by one amount (towards the range's ends)
      const std::int64_t shift = mutateI64(0, rng, someStamp(rec, rng));
      for (RawRecord& r : rs)
        if (auto s = stampOf(r))
          setStamp(r, static_cast<std::int64_t>(static_cast<std::uint64_t>(*s) + static_cast<std::uint64_t>(shift)));
    }
  }
}

/// Damage the CRC guards against, so the reader's corruption paths stay covered.
void corrupt(RawRecording& rec, std::mt19937_64& rng) {
  auto& rs = rec.records;
  switch (below(rng, 7)) {
    case 0:
      if (!rs.empty()) rs[below(rng, rs.size())].breakCrc = true;
      break;
    case 1:
      if (!rs.empty()) rs[below(rng, rs.size())].sync ^= 1u << below(rng, 32);
      break;
    case 2:
      if (!rs.empty()) {
        RawRecord& r = rs[below(rng, rs.size())];
        r.lengthOverride = mutateU32(static_cast<std::uint32_t>(r.payload.size()), rng);
      }
      break;
    case 3:
      if (!rs.empty()) {  // the file cut inside its last record
        std::vector<std::uint8_t> last = serialiseRecording({.records = {rs.back()}});
        rs.pop_back();
        last.erase(last.begin(), last.begin() + kFileHeaderSize);
        last.resize(below(rng, last.size()));
        rec.tail = std::move(last);
      }
      break;
    case 4:
      if (!rs.empty()) rs[below(rng, rs.size())].junk.resize(1 + below(rng, 40), static_cast<std::uint8_t>(rng()));
      break;
    case 5:
      if (oneIn(rng, 2))
        rec.minor = static_cast<std::uint16_t>(oneIn(rng, 2) ? below(rng, 8) : rng());
      else
        rec.major = static_cast<std::uint16_t>(below(rng, 3));
      break;
    default: rec.breakHeaderCrc = true;
  }
}

}  // namespace

bool parseRecording(std::span<const std::uint8_t> bytes, RawRecording& out) {
  if (bytes.size() < kFileHeaderSize) return false;
  out = {};
  std::memcpy(out.magic, bytes.data(), 8);
  ByteReader h(bytes.subspan(8, 4), 8);
  if (!h.u16(out.major, "") || !h.u16(out.minor, "")) return false;
  std::size_t pos = kFileHeaderSize;
  std::vector<std::uint8_t> junk;
  while (bytes.size() - pos >= kRecordHeaderSize) {
    ByteReader r(bytes.subspan(pos, kRecordHeaderSize), pos);
    RawRecord rec;
    std::uint32_t length = 0, crc = 0;
    if (!r.u32(rec.sync, "") || !r.u16(rec.type, "") || !r.u16(rec.flags, "") || !r.u32(length, "") || !r.u32(crc, ""))
      break;
    if (rec.sync != kRecordSync) {  // not a record here: junk up to the next marker
      junk.push_back(bytes[pos++]);
      continue;
    }
    if (length > bytes.size() - pos - kRecordHeaderSize) break;
    rec.junk = std::move(junk);
    junk.clear();
    const auto payload = bytes.subspan(pos + kRecordHeaderSize, length);
    rec.payload.assign(payload.begin(), payload.end());
    out.records.push_back(std::move(rec));
    pos += kRecordHeaderSize + length;
  }
  out.tail = std::move(junk);
  out.tail.insert(out.tail.end(), bytes.begin() + static_cast<std::ptrdiff_t>(pos), bytes.end());
  return true;
}

std::vector<std::uint8_t> serialiseRecording(const RawRecording& r) {
  ByteWriter w;
  w.bytes({r.magic, 8});
  w.u16(r.major);
  w.u16(r.minor);
  w.u32(crc32(std::span<const std::uint8_t>(w.data().data(), 12)) ^ (r.breakHeaderCrc ? 1u : 0u));
  for (const RawRecord& rec : r.records) {
    w.bytes(rec.junk);
    w.u32(rec.sync);
    const std::size_t checked = w.data().size();
    w.u16(rec.type);
    w.u16(rec.flags);
    w.u32(rec.lengthOverride.value_or(static_cast<std::uint32_t>(rec.payload.size())));
    std::uint32_t crc = crc32(std::span<const std::uint8_t>(w.data().data() + checked, 8));
    crc = crc32(rec.payload, crc);
    w.u32(crc ^ (rec.breakCrc ? 0x80000000u : 0u));
    w.bytes(rec.payload);
  }
  w.bytes(r.tail);
  return std::move(w.data());
}

RawRecording freshRecording(std::mt19937_64& rng) {
  RawRecording r;
  std::int64_t stamp = 1'000'000'000;
  for (int i = 0; i < 4; ++i) {
    r.records.push_back(newRecord(r, rng));
    r.records.push_back(makeRecord(RecordType::Frame, validFrame(rng, "front", static_cast<std::uint32_t>(i), stamp)));
    stamp += 33'000'000;
  }
  return r;
}

void mutateRecording(RawRecording& r, std::mt19937_64& rng) {
  const std::size_t steps = 1 + below(rng, 4);
  for (std::size_t i = 0; i < steps; ++i) {
    const std::size_t what = below(rng, 100);
    if (r.records.empty() || what < 25)
      mutateStructure(r, rng);
    else if (what < 95)
      mutatePayload(r.records[below(rng, r.records.size())], r, rng);
    else
      corrupt(r, rng);
  }
}

void crossRecordings(const RawRecording& a, const RawRecording& b, std::mt19937_64& rng, RawRecording& out) {
  out = a;
  out.records.clear();
  out.tail.clear();
  if (oneIn(rng, 2)) {  // a's prefix, b's suffix
    const std::size_t na = below(rng, a.records.size() + 1), nb = below(rng, b.records.size() + 1);
    out.records.assign(a.records.begin(), a.records.begin() + static_cast<std::ptrdiff_t>(na));
    out.records.insert(out.records.end(), b.records.begin() + static_cast<std::ptrdiff_t>(nb), b.records.end());
  } else {  // interleaved
    for (std::size_t i = 0; i < std::max(a.records.size(), b.records.size()); ++i) {
      if (i < a.records.size() && !oneIn(rng, 3)) out.records.push_back(a.records[i]);
      if (i < b.records.size() && !oneIn(rng, 3)) out.records.push_back(b.records[i]);
    }
  }
}

}  // namespace facelight::fuzz
