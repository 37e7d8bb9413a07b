#include "facelight/face/preprocess.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "facelight/face/image_convert.hpp"

namespace facelight::face {

std::string PreprocessOptions::name() const {
  if (isIdentity()) return "none";
  std::ostringstream s;
  const char* sep = "";
  if (gamma != 1.0) {
    s << "gamma" << gamma;
    sep = "+";
  }
  if (claheClip > 0) {
    s << sep << "clahe" << claheClip;
    sep = "+";
  } else if (equalize) {
    s << sep << "histeq";
    sep = "+";
  }
  if (resize != 1.0) s << sep << "x" << resize;
  return s.str();
}

Status PreprocessOptions::validate() const {
  if (!(gamma > 0 && gamma <= 10))
    return makeError("face: preprocess gamma " + std::to_string(gamma) + " not in (0, 10]");
  if (!(claheClip >= 0 && claheClip <= 100))
    return makeError("face: preprocess CLAHE clip limit " + std::to_string(claheClip) + " not in [0, 100]");
  if (!(resize >= 0.25 && resize <= 4))
    return makeError("face: preprocess resize factor " + std::to_string(resize) + " not in [0.25, 4]");
  return {};
}

Result<cv::Mat> preprocess(const cv::Mat& gray, const PreprocessOptions& opt) {
  if (Status s = opt.validate(); !s) return s.error();
  if (gray.empty() || gray.type() != CV_8UC1) return makeError("face: preprocess needs a non-empty 8-bit gray image");
  if (opt.isIdentity()) return gray;
  cv::Mat img = gray;
  if (opt.gamma != 1.0) {
    cv::Mat lut(1, 256, CV_8U);
    for (int i = 0; i < 256; ++i)
      lut.at<std::uint8_t>(i) = cv::saturate_cast<std::uint8_t>(255.0 * std::pow(i / 255.0, opt.gamma) + 0.5);
    cv::Mat out;
    cv::LUT(img, lut, out);
    img = out;
  }
  if (opt.claheClip > 0) {
    cv::Mat out;
    cv::createCLAHE(opt.claheClip, cv::Size(8, 8))->apply(img, out);
    img = out;
  } else if (opt.equalize) {
    cv::Mat out;
    cv::equalizeHist(img, out);
    img = out;
  }
  if (opt.resize != 1.0) {
    cv::Mat out;
    cv::resize(img, out, cv::Size(), opt.resize, opt.resize, opt.resize > 1 ? cv::INTER_LINEAR : cv::INTER_AREA);
    img = out;
  }
  return img;
}

Result<PreparedFrame> prepareFrame(const ImageView& frame, const PreprocessOptions& opt, cv::Mat& scratch) {
  auto gray = grayView(frame, scratch);
  if (!gray) return gray.error();
  auto pre = preprocess(*gray, opt);
  if (!pre) return pre.error();
  return PreparedFrame{*gray, *pre};
}

}  // namespace facelight::face
