// libFuzzer target: arbitrary bytes as a recording. The reader (tolerant and strict), every payload decoder and
// the replay source must never crash, hang or read out of bounds; errors must name an offset.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"

using namespace facelight::drivers;
using namespace facelight::drivers::recording;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  auto strict = RecordingReader::fromBytes(bytes, "fuzz", {.strict = true});
  if (!strict.ok() && strict.error().message.find("fuzz") == std::string::npos) std::abort();  // names the file
  auto r = RecordingReader::fromBytes(bytes, "fuzz");
  if (!r.ok()) return 0;
  const RecordingReader& rec = **r;
  for (const ReadProblem& p : rec.problems())
    if (p.message.find("byte offset") == std::string::npos) std::abort();  // says where
  for (const RecordRef& ref : rec.records()) {
    if (ref.payloadOffset() + ref.length > size) std::abort();
    switch (ref.type) {
      case RecordType::Frame: {
        auto f = rec.frame(ref);
        if (f.ok()) {
          for (const auto& p : f->planes)
            if (p.data() < data || p.data() + p.size() > data + size) std::abort();
          (void)f->info.format.describe();
        }
        break;
      }
      case RecordType::Imu: (void)rec.imu(ref); break;
      case RecordType::Gpio: (void)rec.gpio(ref); break;
      case RecordType::Event: (void)rec.event(ref); break;
      default: break;
    }
  }
  (void)rec.metadata();
  (void)rec.streams();
  auto src = ReplayFrameSource::create(*r);
  if (src.ok() && (*src)->start().ok()) {
    for (int i = 0; i < 64; ++i) {
      NextFrame n = (*src)->next(std::chrono::milliseconds(0));
      if (n.status != NextStatus::Frame) break;
      (void)n.frame.image();
    }
  }
  ImuReplay imu(*r);
  GpioReplay gpio(*r);
  return 0;
}
