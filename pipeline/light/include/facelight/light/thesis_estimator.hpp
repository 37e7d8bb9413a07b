#pragma once
// The thesis's estimator as written (Koc 2011, §3.2 and §3.2.1), kept as the baseline:
//   1. HLS lightness L = (max + min)/2 of the face image;
//   2. bilateral filter (Tomasi & Manduchi 1998; OpenCV's cv::bilateralFilter);
//   3. keep the pixels brighter than the face's mean lightness ("intensity vectors");
//   4. at each, reflect the view ray about the model normal, r = v − 2(v·n)n, and take its spherical angles (Eq. 3.2)
//      θ = acos(z), φ = atan2(y, x) in the camera-facing frame (z towards the camera, x right, y up);
//   5. circular statistics of φ: a circular standard deviation above 20° means another strong light → fuzzy c-means
//      with two clusters on (cos φ, sin φ), repeated per cluster until each is tight;
//   6. zenith: FCM with two clusters on θ; cluster means more than 30° apart → a separate light;
//   7. each cluster's light: the circular mean of φ and the mean of θ, weighted by lightness × membership.
// Its known weakness (why we have the shading estimator): at a diffuse brightness peak n already points at the
// light, so reflecting the view ray doubles the angle from the camera axis.
#include "facelight/light/estimator.hpp"
#include "facelight/light/fcm.hpp"

namespace facelight::light {

struct ThesisSettings {
  int bilateralDiameter = 9;  ///< cv::bilateralFilter d (model pixels)
  double bilateralSigmaColor = 30;
  double bilateralSigmaSpace = 5;
  double thresholdAboveMean = 0;  ///< levels above the face's mean lightness
  double azimuthStdLimit_deg = 20;
  double zenithSplit_deg = 30;
  int maxLights = 3;
  int stride = 1;
  FcmSettings fcm;
  PrepareSettings prepare;
};

class ThesisEstimator final : public LightEstimator {
 public:
  ThesisEstimator(const FaceModel& model, ThesisSettings settings, Clock clock = {});
  [[nodiscard]] std::string name() const override { return "thesis"; }
  [[nodiscard]] LightEstimate estimate(const ImageView& frame, const FaceObservation& face) override;

 private:
  const FaceModel& model_;
  ThesisSettings settings_;
  Clock clock_;
};

}  // namespace facelight::light
