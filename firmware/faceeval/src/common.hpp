#pragma once
// Shared by the studies: parsing a detector combination name, loading and padding the dataset's crops.
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/face/detector.hpp"
#include "study.hpp"

namespace facelight::faceeval {

struct Combo {
  std::string name;  ///< as given: "dlib/gamma0.5+clahe2+refine"
  bool dlib = true;  ///< else Haar
  face::PreprocessOptions pre;
  bool refine = false;
  double threshold = 0;         ///< dlib adjustThreshold
  bool landmarksOnRaw = false;  ///< dlib: fit the landmarks on the plain frame, not the pre-processed one
};

/// "haar/..." or "dlib/..." followed by '+'-joined tokens: none, gammaG, histeq, claheC, xF (resize), refine, thrT,
/// lmraw (landmarks on the plain frame).
[[nodiscard]] Result<Combo> parseCombo(const std::string& name);

/// Builds the detector of a combination (the dlib model is loaded once, on first use, and shared).
[[nodiscard]] Result<std::unique_ptr<face::FaceDetector>> makeDetector(const Combo& combo);
[[nodiscard]] Result<std::shared_ptr<const face::DlibLandmarkModel>> sharedLandmarkModel();

struct Sample {
  std::size_t subject = 0;  ///< index into the dataset's subjects
  datasets::YaleImage image;
  double lightAngle_deg = 0;  ///< angle between the light and the camera axis (towards the camera)
  bool frontal = false;       ///< A+000E+00
};

struct Loaded {
  datasets::YaleDataset dataset;
  std::vector<Sample> samples;
};
/// Scans the dataset and lists every `every`-th image of each subject (the frontal-lit one always). Prints what it
/// skipped on purpose (flagged .pgm.bad files).
[[nodiscard]] Result<Loaded> loadSamples(const StudyOptions& options);

/// The crop read from disk and centred in the study's frame; `origin` receives the crop's top-left in the frame.
[[nodiscard]] Result<cv::Mat> paddedFrame(const Sample& s, const StudyOptions& options, cv::Point& origin);

[[nodiscard]] ImageView viewOf(const cv::Mat& gray);

}  // namespace facelight::faceeval
