#pragma once
// facelight-renderdemo --sweep OUT_DIR [--sweep-size smoke|report] (sweep.cpp): the back path's render as a whole,
// error against CPU time per frame over the settings the renderer exposes, in OUT_DIR/back_render.{csv,md}.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace facelight::renderdemo {

struct SweepOptions {
  std::filesystem::path outDir;
  std::string size = "report";  ///< smoke: tiny pictures, 2 frames (≲ 15 s); report: the daemon's sizes
  int frames = 0;              ///< timed frames per setting and pass (0: the size's: smoke 2 × 1 pass, report 10 × 2)
  bool writePictures = false;  ///< every setting's picture as OUT_DIR/back_render_NN.png
  std::string commandLine;     ///< written at the top of back_render.md
};

/// The calling thread's CPU clock (CLOCK_THREAD_CPUTIME_ID) in ms: what the sweeps time a frame with.
[[nodiscard]] double threadCpuMs();
/// The median (0 for none).
[[nodiscard]] double median(std::vector<double> v);

/// Two 8-bit RGB pictures' difference in sRGB levels: RMS and mean over pixels and channels, the largest, and the
/// share of pixels with a channel more than 8 levels off. The reference is area-resampled to the picture's size.
struct PictureDiff {
  double rms = 0, meanAbs = 0, share8 = 0;
  int maxAbs = 0;
};
[[nodiscard]] PictureDiff comparePictures(const cv::Mat& picture, const cv::Mat& reference);

/// Sets LP_NUM_THREADS=0 in the environment before any EGL display is opened: llvmpipe then rasterises on the calling
/// thread, whose CPU clock is the time measured. Returns the process's exit code.
int runRenderSweep(const SweepOptions& o);

}  // namespace facelight::renderdemo
