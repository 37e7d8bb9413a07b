#pragma once
// A picture of what the front path saw and concluded, for a person checking the unit over SSH (`facelightctl
// snapshot`): the frame as the estimator read it (its luminance), the face's box and landmarks, and in the top-right
// corner a sphere lit by the estimate as the front camera would see it, the strongest light's direction drawn on it;
// a caption with that light's azimuth and elevation (front camera), its confidence and the sun verdict, or why there
// is no light. Drawing only: no files, no threads, no clocks (the daemon writes the PNG).
#include <opencv2/core/mat.hpp>
#include <string>

#include "facelight/core/image.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"
#include "facelight/daemon/back_stage.hpp"
#include "facelight/daemon/front_path.hpp"

namespace facelight::daemon {

/// A unit sphere under `e` as the camera sees it, 8-bit gray, diameter_px square: the pixel at (u, v) of the disc
/// (u right, v down, both in [−1, 1]) has the outward normal n = (u, v, −√(1 − u² − v²)) in the camera frame (x right,
/// y down, z forward: the half facing the camera) and the shading fit's own image model with white albedo,
/// Σ_lights s·max(0, n·l) + Σ_lm Â_l·L_lm·Y_lm(n) (Â = π, 2π/3, π/4: Ramamoorthi & Hanrahan 2001, as
/// light::ShadingEstimator fits it), scaled so the brightest pixel is 235; outside the disc 0. The sphere is what a
/// white ball held beside the face would show. An invalid estimate or diameter_px < 8: an empty Mat.
[[nodiscard]] cv::Mat lightSphere(const LightEstimate& e, int diameter_px);

/// The caption's one line: "light az +31.0 el -12.5 conf 0.83" (front camera, Yale convention, degrees), "overcast",
/// "no face" or the estimator's failure; then the sun verdict if there is one.
[[nodiscard]] std::string snapshotCaption(const FrontResult& r);

/// The back frame's caption: "marker 1.24 m (3 tags) | sun" (or "sun, ephemeris elevation", "overcast"), "no marker"
/// with the note, "not shown" with the note.
[[nodiscard]] std::string backCaption(const BackResult& r);

/// The whole snapshot: BGR, the frame's size. Errors: an unreadable view (ImageView::validate, an unknown format).
[[nodiscard]] Result<cv::Mat> drawFrontSnapshot(const ImageView& frame, const FrontResult& r);

}  // namespace facelight::daemon
