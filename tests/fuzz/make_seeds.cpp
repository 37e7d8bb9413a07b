// Writes a few small valid recordings as the fuzzer's seed corpus (CRC-guarded records are unreachable by blind
// mutation alone). Usage: fuzz_make_seeds DIR
#include <cstdio>
#include <filesystem>
#include <string>

#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  std::filesystem::create_directories(argv[1]);
  const FrameFormat formats[] = {rawFormat(fourcc::kYuyv, 4, 2, 4),
                                 rawFormat(fourcc::kNv12M, 4, 2),
                                 rawFormat(fourcc::kGrey, 3, 3),
                                 {fourcc::kMjpeg, 8, 8, {{0, 16}}}};
  int n = 0;
  for (const FrameFormat& f : formats) {
    const std::string path = std::string(argv[1]) + "/seed" + std::to_string(n++) + ".flrec";
    auto sink = openFileSink(path, true);
    if (!sink) return 1;
    auto w = RecordingWriter::create(std::move(sink.value()));
    if (!w) return 1;
    (void)(*w)->writeMetadata(R"({"board":"seed"})");
    for (std::uint32_t i = 0; i < 2; ++i) {
      OwnedFrame fr = makeSyntheticFrame(f, i ? "back" : "front", i, Timestamp{Duration{1000 * i}});
      if (isCompressed(f.fourcc)) fr.planeBytes[0] = {0xFF, 0xD8, 1, 2, 0xFF, 0xD9};
      (void)(*w)->writeFrame(fr.info, fr.planes());
      ImuSample s;
      s.stamp = Timestamp{Duration{500 * i}};
      s.hasAccel = true;
      (void)(*w)->writeImu(s);
      (void)(*w)->writeGpio({Timestamp{Duration{7}}, "snapshot", GpioEdge::Falling});
      (void)(*w)->writeEvent({"front", {SourceEventKind::FrameDropped, Timestamp{Duration{3}}, 2, "seed"}});
    }
  }
  return 0;
}
