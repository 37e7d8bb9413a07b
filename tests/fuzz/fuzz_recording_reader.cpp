// libFuzzer target: arbitrary bytes as a recording (libFuzzer's own byte mutations). The reader (tolerant and
// strict), every payload decoder and the replay sources must never crash, hang or read out of bounds; errors must
// name an offset (recording_checks.hpp). Blind mutations rarely carry a valid CRC: fuzz_recording_structured is the
// one that gets past the checksums; this one keeps the byte-level corruption paths honest.
#include <cstddef>
#include <cstdint>

#include "recording_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  facelight::fuzz::checkRecording(data, size);
  return 0;
}
