#pragma once
// From a borrowed ImageView to the 8-bit gray cv::Mat the detectors work on. Gray8 and the Y plane of NV12 are
// wrapped without a copy (cv::Mat(h, w, type, data, stride)); RGB8, BGR8 and YUYV are converted into `scratch`.
#include <opencv2/core.hpp>

#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"

namespace facelight::face {

/// Validates `frame` (ImageView::validate: null data, sizes, stride) and returns an 8-bit, 1-channel view of its
/// luminance. The returned Mat borrows either `frame`'s buffer or `scratch`; keep both alive while it is used.
[[nodiscard]] Result<cv::Mat> grayView(const ImageView& frame, cv::Mat& scratch);

enum class PadMode {
  MidGray,    ///< the rest of the frame is 128
  Replicate,  ///< the crop's border pixels are repeated outwards (cv::BORDER_REPLICATE)
};

/// Places an 8-bit gray `crop` centred in a width x height frame (the top-left corner at ((W − w)/2, (H − h)/2),
/// integer division), the rest filled as `mode` says. Errors: a frame smaller than the crop, an empty crop.
/// Used to give the detectors the context a camera frame has around a tightly cropped dataset face.
[[nodiscard]] Result<cv::Mat> padIntoFrame(const cv::Mat& crop, int width, int height, PadMode mode);

}  // namespace facelight::face
