// libFuzzer target: arbitrary bytes as a board file (board/*.toml, schema board/README.md). parseBoardConfig must
// never crash, hang or throw: a bad file is an error naming the file (and, for a TOML error, its line), a good one a
// config whose values passed validation. Seeds: board/*.toml; dictionary: board.dict (the schema's keys and values).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "facelight/board/board_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto b = facelight::board::parseBoardConfig(text, "fuzz/board.toml");
  if (!b) {
    if (b.error().message.find("fuzz/board.toml") == std::string::npos) std::abort();  // names the file
    return 0;
  }
  (void)b->resolve(b->front.calibration);
  (void)b->resolve(b->back.calibration);
  (void)b->imu.R_device_chip();
  if (b->imu.magnetometer) (void)b->imu.magnetometer->axes.matrix();
  return 0;
}
