#pragma once
// A recording as the structure-aware fuzzer sees it: the file header and a list of records, each payload either as
// its fields (frame, IMU, GPIO, event, metadata) or as raw bytes, so a mutation changes a field — a stamp, a size, a
// stride, a count, a string — and serialise() writes the file again with valid sync markers, lengths and CRCs
// (unless a record is marked to be corrupted). The field layout is docs/recording-format.md's; the bytes are
// written and read with format.hpp's ByteWriter/ByteReader and checksummed with its crc32().
#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace facelight::fuzz {

struct RawRecord {
  std::vector<std::uint8_t> junk;  ///< bytes before the record (not a record: the reader must resynchronise)
  std::uint32_t sync = 0;          ///< the format's marker unless corrupted
  std::uint16_t type = 0;
  std::uint16_t flags = 0;
  std::vector<std::uint8_t> payload;
  bool breakCrc = false;                        ///< written with a wrong CRC
  std::optional<std::uint32_t> lengthOverride;  ///< written with this length instead of the payload's
};

struct RawRecording {
  std::uint8_t magic[8] = {'F', 'L', 'R', 'E', 'C', 'O', 'R', 'D'};
  std::uint16_t major = 1;
  std::uint16_t minor = 0;
  bool breakHeaderCrc = false;
  std::vector<RawRecord> records;
  std::vector<std::uint8_t> tail;  ///< what follows the last whole record (a truncated one)
};

/// Splits a file into header and records without checking CRCs (a mutated file is healed by serialise()); false
/// when it is shorter than a header.
[[nodiscard]] bool parseRecording(std::span<const std::uint8_t> bytes, RawRecording& out);
[[nodiscard]] std::vector<std::uint8_t> serialiseRecording(const RawRecording& r);

/// A small valid recording to start from when the input is not one.
[[nodiscard]] RawRecording freshRecording(std::mt19937_64& rng);

/// Mutates `r` at the level of records and fields (a few steps). Deterministic in `rng`.
void mutateRecording(RawRecording& r, std::mt19937_64& rng);

/// Records of `a` and `b` mixed (prefix/suffix, interleaved) into `out`.
void crossRecordings(const RawRecording& a, const RawRecording& b, std::mt19937_64& rng, RawRecording& out);

}  // namespace facelight::fuzz
