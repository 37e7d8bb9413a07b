#pragma once
// Face detectors. Both take a borrowed frame (Gray8, Rgb8, Bgr8, Yuyv or Nv12 with explicit stride) and return the
// faces found as FaceObservation (facelight/core/face.hpp), best first, in the frame's pixel coordinates.
//
//  * HaarFaceDetector: the thesis's path (Koc 2011, §3.1.2): OpenCV's Viola–Jones face cascade, the eye cascade in
//    the face's upper half, roll from the eyes by Eq. 3.1. No 3-D pose.
//  * DlibFaceDetector: dlib's HOG + linear SVM frontal face detector (Dalal & Triggs 2005; King, "Max-Margin Object
//    Detection", 2015) and the 68-point shape predictor (Kazemi & Sullivan, CVPR 2014, an ensemble of regression
//    trees), then full head pose against a 3-D landmark template (pose.hpp) when one is given.
//
// Threads: a detector instance keeps scratch buffers and OpenCV/dlib detector state: call one instance from one
// thread at a time. The landmark model (DlibLandmarkModel) is immutable once loaded and may be shared by any number
// of detectors on any threads.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/face.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/face/pose.hpp"
#include "facelight/face/preprocess.hpp"

namespace facelight::face {

class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  /// Faces found in `frame`, best first; an empty vector when there is none. Errors: a bad frame (null, size,
  /// stride, format).
  [[nodiscard]] virtual Result<std::vector<FaceObservation>> detect(const ImageView& frame) = 0;
  [[nodiscard]] virtual std::string name() const = 0;
};

/// Mean detector boxes in the 168x192 model-crop frame, measured on the 18 frontal-lit (A+000E+00) yaleb-dev crops
/// padded into 640x480 (`facelight-faceeval boxes --data ../shared/data/yaleb-dev`).
inline constexpr Rect kHaarBoxInModel{-41.5, -49.5, 250.7, 250.7};
inline constexpr Rect kDlibBoxInModel{-32.8, -16.7, 232.7, 232.7};

// ---- Haar (the thesis) --------------------------------------------------------------------------------------------

inline constexpr const char* kDefaultFaceCascade =
    "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
inline constexpr const char* kDefaultEyeCascade = "/usr/share/opencv4/haarcascades/haarcascade_eye.xml";

struct HaarOptions {
  std::filesystem::path faceCascade = kDefaultFaceCascade;  ///< Debian package opencv-data
  std::filesystem::path eyeCascade = kDefaultEyeCascade;
  PreprocessOptions preprocess;
  double scaleFactor = 1.1;  ///< cascade pyramid step (cv::CascadeClassifier::detectMultiScale)
  int minNeighbors = 3;      ///< overlapping hits needed for a face
  int minFaceSize_px = 80;   ///< smallest face searched, in frame pixels (the thesis's 20-80 cm range at 640x480)
  /// The template whose eye rings (iBUG 36-41, 42-47) place the model crop from the two eyes; empty → the generic one.
  LandmarkTemplate model;
  /// The face box in the model crop's pixels, used to place the crop when the eyes are not found (then the roll is 0,
  /// as Eq. 3.1's third case). The mean Haar box on the frontal-lit yaleb-dev crops (`facelight-faceeval boxes`).
  Rect boxInModel = kHaarBoxInModel;
};

class HaarFaceDetector final : public FaceDetector {
 public:
  /// Loads both cascades. Errors name the file that is missing or not a cascade.
  [[nodiscard]] static Result<std::unique_ptr<HaarFaceDetector>> create(const HaarOptions& options = {});
  ~HaarFaceDetector() override;
  [[nodiscard]] Result<std::vector<FaceObservation>> detect(const ImageView& frame) override;
  /// The landmarks of a Haar face are its two eye centres: [0] on the image's left, [1] on the image's right (none
  /// when the eye cascade did not find two eyes, one on each side of the box centre).
  [[nodiscard]] std::string name() const override { return "haar/" + options_.preprocess.name(); }

 private:
  struct Impl;
  explicit HaarFaceDetector(std::unique_ptr<Impl> impl, HaarOptions options);
  std::unique_ptr<Impl> impl_;
  HaarOptions options_;
};

// ---- dlib HOG + 68 landmarks --------------------------------------------------------------------------------------

inline constexpr const char* kDefaultLandmarkModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

/// dlib's 68-point shape predictor (Debian package libdlib-data, ~100 MB; loading takes ~1-2 s, so load it once and
/// share the pointer).
class DlibLandmarkModel {
 public:
  [[nodiscard]] static Result<std::shared_ptr<const DlibLandmarkModel>> load(
      const std::filesystem::path& file = kDefaultLandmarkModel);
  ~DlibLandmarkModel();
  DlibLandmarkModel(const DlibLandmarkModel&) = delete;
  DlibLandmarkModel& operator=(const DlibLandmarkModel&) = delete;
  struct Impl;
  [[nodiscard]] const Impl& impl() const { return *impl_; }

 private:
  explicit DlibLandmarkModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Which of the 68 landmarks the in-image similarity (scale, roll, offset) is fitted on, with what weight per iBUG
/// group, and whether robustly.
struct SimilarityFit {
  double jaw = 0;    ///< 0-16: the contour moves with side light and head turns
  double brows = 1;  ///< 17-26
  double nose = 1;   ///< 27-35
  double eyes = 1;   ///< 36-47
  double mouth = 1;  ///< 48-67
  /// > 0: robust fit (fitRobustSimilarity) with this Huber threshold in template pixels; 0: weighted least squares.
  double huber_px = 0;
  [[nodiscard]] std::vector<double> weights68() const;
  [[nodiscard]] Status validate() const;
};

/// How completeFromLandmarks turns 68 landmarks and a 3-D template into a head rotation.
struct HeadPoseOptions {
  /// Scaled orthographic (solveWeakPerspectivePose) instead of perspective-n-point: for a camera whose intrinsics are
  /// unknown (PnP with an assumed field of view tilts the pitch: −4.4° on yaleb-dev's padded crops against −0.1°).
  bool weakPerspective = false;
  /// Yaw and pitch shrunk towards frontal by these gains (shrinkHeadPose; 1 = as measured), roll kept.
  double yawGain = 1.0, pitchGain = 1.0;
  [[nodiscard]] Status validate() const;
};

struct DlibOptions {
  PreprocessOptions preprocess;
  /// Added to the HOG detector's SVM threshold; negative values find more faces (and more false ones). dlib's own
  /// examples use 0.
  double adjustThreshold = 0.0;
  /// Landmark refinement: after the first fit, re-centre the box on the landmarks (the detector's box convention,
  /// `boxFromLandmarks`) and run the shape predictor again from it. Costs one more fit (~1 ms).
  bool refineLandmarks = false;
  /// Run the shape predictor on the pre-processed image (else on the plain gray frame).
  bool landmarksOnPreprocessed = true;
  /// Box jitter: besides the box itself, run the shape predictor from this many boxes shifted / scaled by
  /// `jitterFraction` of the box size (left, right, up, down, smaller, larger, in that order; at most 6) and take each
  /// landmark's coordinate-wise median. Costs one fit (~1 ms) per box. 0 = off.
  int jitterBoxes = 0;
  double jitterFraction = 0.05;
  SimilarityFit similarity;  ///< the landmark → crop-frame similarity fit
  /// 3-D template for the head pose; empty → no PnP (R_cam_head stays identity, poseFromLandmarks false).
  LandmarkTemplate model;
  std::optional<PinholeIntrinsics> camera;  ///< needed with `model`; absent → PinholeIntrinsics::assumed(frame size)
  HeadPoseOptions pose;                     ///< with `model`: how the 3-D pose is solved and shrunk
};

class DlibFaceDetector final : public FaceDetector {
 public:
  [[nodiscard]] static Result<std::unique_ptr<DlibFaceDetector>> create(std::shared_ptr<const DlibLandmarkModel> model,
                                                                        DlibOptions options = {});
  ~DlibFaceDetector() override;
  [[nodiscard]] Result<std::vector<FaceObservation>> detect(const ImageView& frame) override;
  [[nodiscard]] std::string name() const override;

  /// Only the landmarks (and pose) for a face whose box is already known, e.g. predicted by the tracker: no detection.
  [[nodiscard]] Result<FaceObservation> fitLandmarks(const ImageView& frame, const Rect& box);

  [[nodiscard]] const DlibOptions& options() const { return options_; }

 private:
  struct Impl;
  DlibFaceDetector(std::unique_ptr<Impl> impl, DlibOptions options);
  std::unique_ptr<Impl> impl_;
  DlibOptions options_;
};

/// The similarity from the template's (x, y) onto 68 landmarks, fitted with `fit`'s group weights (by default the
/// inner points 17-67: the jaw line is the least stable under side light and head turns).
[[nodiscard]] Result<Similarity2> fitLandmarkSimilarity(const std::vector<Vec2>& landmarks68,
                                                        const LandmarkTemplate& model, const SimilarityFit& fit = {});

/// The box dlib's HOG detector would report for a face with these 68 landmarks: kDlibBoxInModel carried through the
/// landmark similarity (its centre and scale; the box stays axis-aligned).
[[nodiscard]] Result<Rect> boxFromLandmarks(const std::vector<Vec2>& landmarks68, const LandmarkTemplate& model,
                                            const SimilarityFit& fit = {});

/// The coordinate-wise median of several fits of the same landmarks (each the same length; an even count takes the
/// mean of the two middle values). Errors: no fit, or fits of different lengths.
[[nodiscard]] Result<std::vector<Vec2>> medianLandmarks(const std::vector<std::vector<Vec2>>& fits);

/// Completes `face` from its 68 landmarks: scale, roll, offset from fitLandmarkSimilarity and, with a template,
/// R_cam_head from solveHeadPose (needs a camera) or solveWeakPerspectivePose (`pose.weakPerspective`, needs none),
/// shrunk by its gains (shrinkHeadPose), and the view it implies (poseFromLandmarks = true).
[[nodiscard]] Status completeFromLandmarks(FaceObservation& face, const LandmarkTemplate& model,
                                           const std::optional<PinholeIntrinsics>& camera,
                                           const SimilarityFit& fit = {}, const HeadPoseOptions& pose = {});

}  // namespace facelight::face
