#pragma once
// Light estimation from a face: the common interface, the frame preparation both estimators share, and the
// fixed-guess baseline. Frames: see conventions.hpp (camera) and face_model.hpp (model/head frame).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/face.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"
#include "facelight/light/face_model.hpp"

namespace facelight::light {

/// The frame resampled into the face model's pixel grid.
struct FaceSamples {
  int width = 0, height = 0;
  std::vector<float> gray;              ///< linear luminance, 8-bit scale (0..255); NaN where outside the frame
  std::vector<Vec3f> rgb;               ///< linear R, G, B (empty for gray or YUV frames)
  std::vector<std::uint8_t> lightness;  ///< HLS lightness (max+min)/2 of the 8-bit values (thesis §3.2), 0 outside
};

struct PrepareSettings {
  double inputGamma = 1.0;  ///< 1: linear sensor data (Yale B); 2.2: an sRGB-encoded camera stream
  int sampleStride = 1;     ///< fill only model pixels whose x and y are multiples of this (others stay NaN / 0)
};

struct ShapeWarp;  // shape_warp.hpp

/// Samples `frame` at the model's pixel centres through the face's similarity transform
/// (image = scale · Rot(roll) · crop + offset, crop = (model + ½)/model.scale − ½), box-filtering when the frame is
/// finer than the model. Accepts GRAY8, RGB8, BGR8, YUYV, NV12 (colour for RGB/BGR only).
/// With a `warp` (this user's shape), each model pixel's crop position is first moved by its shift.
[[nodiscard]] Result<FaceSamples> prepareFaceSamples(const ImageView& frame, const FaceObservation& face,
                                                     const FaceModel& model, const PrepareSettings& s,
                                                     const ShapeWarp* warp = nullptr);

/// A face observation that says "the frame is the model's aligned crop" (the --align crop evaluation).
[[nodiscard]] FaceObservation alignedCropObservation();

/// Monotonic milliseconds, supplied by the caller (the firmware's clock; tests pass none). Pure code never reads one.
using Clock = std::function<double()>;

/// Appends each stage's time to an estimate's timings, measured with the caller's clock (zeros without one).
class StageTimer {
 public:
  StageTimer(const Clock& clock, LightEstimate& estimate) : clock_(clock), est_(estimate), t0_(now()) {}
  void lap(const char* stage) {
    const double t = now();
    est_.timings.push_back({stage, t - t0_});
    t0_ = t;
  }

 private:
  [[nodiscard]] double now() const { return clock_ ? clock_() : 0.0; }
  const Clock& clock_;
  LightEstimate& est_;
  double t0_;
};

/// The first stage every estimator shares: prepareFaceSamples, timed as "prepare"; on failure the reason goes into
/// `estimate.failure` and nothing is returned.
[[nodiscard]] std::optional<FaceSamples> prepareStage(const ImageView& frame, const FaceObservation& face,
                                                      const FaceModel& model, const PrepareSettings& s,
                                                      LightEstimate& estimate, StageTimer& timer,
                                                      const ShapeWarp* warp = nullptr);

class LightEstimator {
 public:
  virtual ~LightEstimator() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  /// Thread-compatible: one instance per thread. The model must outlive the estimator.
  [[nodiscard]] virtual LightEstimate estimate(const ImageView& frame, const FaceObservation& face) = 0;
};

/// Always answers "the light is behind the camera" (frontal): the baseline every estimator must beat.
class FrontalGuess final : public LightEstimator {
 public:
  [[nodiscard]] std::string name() const override { return "frontal"; }
  [[nodiscard]] LightEstimate estimate(const ImageView& frame, const FaceObservation& face) override;
};

}  // namespace facelight::light
