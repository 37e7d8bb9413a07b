#pragma once
// The threaded bake of facelight-bake: each pass split over vertex chunks across `threads` (the main thread works
// too and draws the progress bar on stderr). The result does not depend on the split (tests/prt).
#include <cstdint>

#include "facelight/render/transfer.hpp"

namespace facelight::bake {

struct BakeRun {
  double seconds = 0;
  std::uint64_t rays = 0;
};

BakeRun runBake(prt::TransferBaker& b, unsigned threads);

}  // namespace facelight::bake
