#include "facelight/face/image_convert.hpp"

#include <opencv2/imgproc.hpp>
#include <string>

namespace facelight::face {

Result<cv::Mat> grayView(const ImageView& frame, cv::Mat& scratch) {
  if (Status s = frame.validate(); !s) return makeError("face: bad input frame: " + s.error().message);
  // OpenCV takes a const-less pointer; the Mat is only ever read.
  auto* data = const_cast<std::uint8_t*>(frame.data);  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  switch (frame.format) {
    case PixelFormat::Gray8:
    case PixelFormat::Nv12:  // the first plane is the full-resolution Y
      return cv::Mat(frame.height, frame.width, CV_8UC1, data, frame.stride);
    case PixelFormat::Rgb8:
      cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, data, frame.stride), scratch, cv::COLOR_RGB2GRAY);
      return scratch;
    case PixelFormat::Bgr8:
      cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, data, frame.stride), scratch, cv::COLOR_BGR2GRAY);
      return scratch;
    case PixelFormat::Yuyv:
      cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC2, data, frame.stride), scratch, cv::COLOR_YUV2GRAY_YUY2);
      return scratch;
  }
  return makeError("face: unsupported pixel format " + std::string(toString(frame.format)));
}

Result<cv::Mat> padIntoFrame(const cv::Mat& crop, int width, int height, PadMode mode) {
  if (crop.empty() || crop.type() != CV_8UC1) return makeError("face: padding needs a non-empty 8-bit gray crop");
  if (width < crop.cols || height < crop.rows)
    return makeError("face: pad frame " + std::to_string(width) + "x" + std::to_string(height) +
                     " is smaller than the crop " + std::to_string(crop.cols) + "x" + std::to_string(crop.rows));
  const int left = (width - crop.cols) / 2, top = (height - crop.rows) / 2;
  cv::Mat out;
  cv::copyMakeBorder(crop, out, top, height - crop.rows - top, left, width - crop.cols - left,
                     mode == PadMode::Replicate ? cv::BORDER_REPLICATE : cv::BORDER_CONSTANT, cv::Scalar(128));
  return out;
}

}  // namespace facelight::face
