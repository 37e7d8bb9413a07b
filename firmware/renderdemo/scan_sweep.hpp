#pragma once
// facelight-renderdemo --scan-sweep OUT_DIR [--scan-sweep-size smoke|report] (scan_sweep.cpp): a scanned find's
// budget — triangles × transfer/sky bands × texture size — error against a brute-force path-traced reference of the
// same scan under the same sky (path_reference.hpp), and the CPU per frame, in OUT_DIR/scan_budget.{csv,md} (with
// OUT_DIR/scan_reference.png and scan_gl_band6.png, the renderer's own best picture of the source).
#include <filesystem>
#include <string>

namespace facelight::renderdemo {

struct ScanSweepOptions {
  std::filesystem::path outDir;
  std::string size = "report";  ///< smoke: a small scan and pictures (≲ 20 s); report: the daemon's sizes
  std::string commandLine;      ///< written at the top of scan_budget.md
};

/// Sets LP_NUM_THREADS=0 before EGL starts (as runRenderSweep). Returns the process's exit code.
int runScanSweep(const ScanSweepOptions& o);

}  // namespace facelight::renderdemo
