// Writes the fuzzers' seed corpora (tests/fuzz/corpus/, README.md there says how to regenerate them):
//   fuzz_make_seeds recording DIR     small valid recordings through RecordingWriter: every pixel format, two
//                                     streams, IMU/GPIO/event/metadata records, sequence gaps and wraps, reordered
//                                     and extreme stamps, and the CRC-valid frame stamped INT64_MIN that crashed
//                                     the daemon (issue 26, break 1)
//   fuzz_make_seeds diagnostics DIR   request lines as facelightctl sends them (first byte: the fuzzer's chunk size)
// (fuzz_make_seeds DIR is the recording corpus, as before.)
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;

namespace {

struct Seed {
  std::string name;
  FrameFormat format;
  int frames = 2;
  std::vector<std::int64_t> stamps;     ///< per frame; empty: 33 ms apart from 1 s
  std::vector<std::uint32_t> sequence;  ///< per frame; empty: 0, 1, 2...
  bool twoStreams = false;
  bool sensors = true;  ///< IMU samples, a button press, an event
};

bool writeSeed(const std::string& dir, const Seed& s) {
  auto sink = openFileSink(dir + "/" + s.name + ".flrec", true);
  if (!sink) return false;
  auto w = RecordingWriter::create(std::move(sink.value()));
  if (!w) return false;
  (void)(*w)->writeMetadata(R"({"board":"seed","site":{"latitude_deg":37.97,"longitude_deg":23.72}})");
  for (int i = 0; i < s.frames; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const std::int64_t stamp = k < s.stamps.size() ? s.stamps[k] : 1'000'000'000 + 33'000'000 * std::int64_t{i};
    const std::uint32_t seq = k < s.sequence.size() ? s.sequence[k] : static_cast<std::uint32_t>(i);
    for (int stream = 0; stream < (s.twoStreams ? 2 : 1); ++stream) {
      OwnedFrame fr = makeSyntheticFrame(s.format, stream ? "back" : "front", seq, Timestamp{Duration{stamp}});
      if (isCompressed(s.format.fourcc)) fr.planeBytes[0] = {0xFF, 0xD8, 1, 2, 3, 4, 0xFF, 0xD9};
      fr.info.controls.exposure_us = 8000;
      fr.info.controls.analogueGain = 2.0;
      fr.info.controls.autoExposure = true;
      (void)(*w)->writeFrame(fr.info, fr.planes());
    }
    if (!s.sensors) continue;
    ImuSample imu;
    imu.stamp = Timestamp{Duration{stamp - 2'000'000}};
    imu.hasAccel = imu.hasGyro = true;
    imu.hasMag = i % 2 == 0;
    imu.accel_mps2 = {0.1, 0.2, 9.81};
    imu.gyro_radps = {0.01, -0.02, 0.0};
    imu.mag_uT = {21.0, 1.5, -39.0};
    imu.temperature_C = 24.5;
    (void)(*w)->writeImu(imu);
    if (i == 0) (void)(*w)->writeGpio({Timestamp{Duration{stamp + 5}}, "snapshot", GpioEdge::Falling});
    if (i == 1)
      (void)(*w)->writeEvent({"front", {SourceEventKind::FrameDropped, Timestamp{Duration{stamp}}, 2, "seed gap"}});
  }
  return true;
}

int recordingSeeds(const std::string& dir) {
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
  const FrameFormat yuyv = rawFormat(fourcc::kYuyv, 4, 2, 4);
  const FrameFormat grey = rawFormat(fourcc::kGrey, 2, 2);
  const std::vector<Seed> seeds = {
      {.name = "yuyv", .format = yuyv},
      {.name = "nv12", .format = rawFormat(fourcc::kNv12, 4, 2)},
      {.name = "nv12m", .format = rawFormat(fourcc::kNv12M, 4, 2)},
      {.name = "grey", .format = rawFormat(fourcc::kGrey, 3, 3)},
      {.name = "rgb3", .format = rawFormat(fourcc::kRgb24, 3, 2, 2)},
      {.name = "bgr3", .format = rawFormat(fourcc::kBgr24, 2, 2)},
      {.name = "mjpeg", .format = {fourcc::kMjpeg, 8, 8, {{0, 16}}}},
      {.name = "two-streams", .format = rawFormat(fourcc::kGrey, 4, 2), .frames = 3, .twoStreams = true},
      {.name = "gap", .format = grey, .frames = 3, .sequence = {0, 1, 7}},
      {.name = "seq-wrap", .format = grey, .frames = 3, .sequence = {0xfffffffe, 0xffffffff, 0}},
      {.name = "reordered", .format = grey, .frames = 3, .stamps = {1'000'000'000, 900'000'000, 1'100'000'000}},
      {.name = "same-stamp", .format = grey, .frames = 3, .stamps = {5, 5, 5}},
      {.name = "negative", .format = grey, .stamps = {-1'000'000'000, -1}},
      {.name = "frames-only", .format = yuyv, .frames = 4, .sensors = false},
      // issue 26, break 1: a CRC-valid frame stamped INT64_MIN after a normal one crashed the sequence tracker
      {.name = "int64-min-stamp", .format = grey, .stamps = {1'000'000'000, kMin}, .sensors = false},
      {.name = "far-apart", .format = grey, .stamps = {-((std::int64_t{1} << 62) - 1), (std::int64_t{1} << 62) - 1}},
  };
  for (const Seed& s : seeds)
    if (!writeSeed(dir, s)) return 1;
  return 0;
}

int diagnosticsSeeds(const std::string& dir) {
  const std::vector<std::pair<std::string, std::string>> seeds = {
      {"ping", std::string("\x40") + "ping\n"},
      {"status", std::string("\x40") + "status\r\n"},
      {"light", std::string("\x01") + "light\n"},
      {"snapshot", std::string("\x03") + "snapshot"},
      {"record-start", std::string("\x40") + "record start  my session.flrec  \n"},
      {"record-stop", std::string("\x07") + "record stop\n"},
      {"record", std::string("\x40") + "record\n"},
      {"bad-utf8", std::string("\x40") + "record start \xff\xfe\xc3(.flrec\n"},
      {"unknown", std::string("\x40") + "what is this\nping\n"},
      {"empty", std::string("\x40")},
      {"long", std::string("\x3f") + std::string(1100, 'x') + "\n"},
  };
  for (const auto& [name, bytes] : seeds) {
    std::ofstream f(dir + "/" + name, std::ios::binary);
    f << bytes;
    if (!f) return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string kind = argc == 3 ? argv[1] : "recording";
  if (argc < 2 || argc > 3 || (kind != "recording" && kind != "diagnostics")) {
    std::fprintf(stderr, "usage: %s [recording|diagnostics] DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[argc - 1];
  std::filesystem::create_directories(dir);
  return kind == "recording" ? recordingSeeds(dir) : diagnosticsSeeds(dir);
}
