#pragma once
// Pre-processing for harsh light before detection. The Yale B crops lit from the side are half black; the detectors'
// features (Haar contrasts, HOG gradients) then vanish on one side. Each option is cheap and selectable, and
// facelight-faceeval measures what each one buys.
#include <opencv2/core.hpp>
#include <string>

#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"

namespace facelight::face {

struct PreprocessOptions {
  /// out = 255 (in / 255)^gamma; gamma < 1 lifts the shadows (0.5 is a square root). 1 = off. Must be in (0, 10].
  double gamma = 1.0;
  bool equalize = false;  ///< global histogram equalisation (cv::equalizeHist)
  /// CLAHE (Zuiderveld 1994) clip limit on 8x8 tiles; 0 = off. Applied after gamma, instead of `equalize` if both.
  double claheClip = 0.0;
  /// Resampling before detection: 2 = bilinear upsampling x2 for faces smaller than the detector's window (80 px for
  /// dlib's HOG, the cascade's 24 px times its minimum size), 0.5 = area downsampling for speed when faces are large.
  /// In [0.25, 4]; 1 = off. Detections are reported in the frame's own pixels whatever the factor.
  double resize = 1.0;

  [[nodiscard]] bool isIdentity() const { return gamma == 1.0 && !equalize && claheClip <= 0 && resize == 1.0; }
  /// Short stable name for reports: "none", "gamma0.5+clahe2+x2", ...
  [[nodiscard]] std::string name() const;
  [[nodiscard]] Status validate() const;
};

/// Applies `opt` to an 8-bit gray image (gamma → CLAHE or equalisation → resampling). The identity returns `gray`
/// itself (no copy). Coordinates in the result are `opt.resize` times those in `gray`.
[[nodiscard]] Result<cv::Mat> preprocess(const cv::Mat& gray, const PreprocessOptions& opt);

/// What a detector starts from: the frame's luminance (grayView) and its pre-processed version.
struct PreparedFrame {
  cv::Mat gray;  ///< borrows the frame or `scratch`
  cv::Mat pre;   ///< `gray` itself when the options are the identity
};
[[nodiscard]] Result<PreparedFrame> prepareFrame(const ImageView& frame, const PreprocessOptions& opt,
                                                 cv::Mat& scratch);

}  // namespace facelight::face
