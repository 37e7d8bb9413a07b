// libFuzzer target with a structure-aware mutator: the input is parsed as a recording (header + records), mutated
// at the level of records and fields (recording_model.cpp: stamps at the range's ends and out of order, sizes,
// strides, plane counts, pixel formats, sequence numbers, strings, IMU/GPIO/event fields, types, flags; records
// inserted, dropped, duplicated, swapped) and written again with valid sync markers and CRCs, so the decoders, the
// replay sources and the sequence tracker behind the CRC check are reached. One mutation in 16 is libFuzzer's own on
// the raw bytes, and a few of the structured ones break a CRC, a marker or a length, so the corruption paths stay
// covered. The checks are fuzz_recording_reader's (recording_checks.hpp).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <random>

#include "recording_checks.hpp"
#include "recording_model.hpp"

using namespace facelight::fuzz;

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t maxSize);

namespace {

std::size_t emit(const RawRecording& rec, std::uint8_t* data, std::size_t maxSize) {
  RawRecording fit = rec;
  std::vector<std::uint8_t> bytes = serialiseRecording(fit);
  while (bytes.size() > maxSize && !fit.records.empty()) {  // too big for libFuzzer's -max_len: drop records
    fit.records.erase(fit.records.begin() + static_cast<std::ptrdiff_t>(fit.records.size() / 2));
    bytes = serialiseRecording(fit);
  }
  if (bytes.size() > maxSize) return 0;
  std::memcpy(data, bytes.data(), bytes.size());
  return bytes.size();
}

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t maxSize,
                                               unsigned int seed) {
  std::mt19937_64 rng(seed);
  if (rng() % 16 == 0) return LLVMFuzzerMutate(data, size, maxSize);
  RawRecording rec;
  if (!parseRecording({data, size}, rec) || rng() % 64 == 0) rec = freshRecording(rng);
  mutateRecording(rec, rng);
  const std::size_t n = emit(rec, data, maxSize);
  return n > 0 ? n : LLVMFuzzerMutate(data, size, maxSize);
}

extern "C" std::size_t LLVMFuzzerCustomCrossOver(const std::uint8_t* data1, std::size_t size1,
                                                 const std::uint8_t* data2, std::size_t size2, std::uint8_t* out,
                                                 std::size_t maxOutSize, unsigned int seed) {
  std::mt19937_64 rng(seed);
  RawRecording a, b, mixed;
  if (!parseRecording({data1, size1}, a) || !parseRecording({data2, size2}, b)) return 0;
  crossRecordings(a, b, rng, mixed);
  return emit(mixed, out, maxOutSize);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  checkRecording(data, size);
  return 0;
}
