#pragma once
// The back path as the daemon's render thread drives it, without the GL behind it (back_path.hpp's BackPath is the
// unit's; the daemon library stays free of EGL so its sanitizer tests need no display).
#include <limits>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/image.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/daemon/camera_photometry.hpp"
#include "facelight/tracking/marker_tracker.hpp"

namespace facelight::daemon {

/// One back frame as the render thread hands it over: its picture, stamp, sequence and recorded exposure.
struct BackFrame {
  ImageView view;
  Timestamp stamp;
  std::uint32_t sequence = 0;
  FrameExposure exposure;
  /// With a diffuse face light: the ephemeris's sun through the checked compass (front-camera frame, turned like the
  /// face light; HeldLight::shadedSun). The back path draws it when the marker reads sunlight (the face is shaded,
  /// the ground is not).
  std::optional<Vec3> shadedSunFront;
};

/// How the find was drawn (issue 28) and the light on the ground it was drawn under.
struct BackPhotometry {
  /// "camera": through the back camera's exposure and encoding (the find exposed like the ground behind it);
  /// "reinhard": the HDR find tone mapped alone, `displayWhy` says why (response or exposure unknown).
  std::string display = "reinhard";
  std::string displayWhy;
  double signalPerLuminance = 0;  ///< the frame's full-scale signal per cd/m² (camera display)
  /// The marker cells' illuminance on the ground this frame (lux, luminous) and its 1-σ; none: `groundWhy`.
  std::optional<double> groundLux, groundLuxSigma;
  /// The colour of the ground's light (sun and sky together) from the cells' R, G, B: its correlated colour
  /// temperature (photometry::cctOfCameraRgb_K; none when the reading is grey or off the locus).
  std::optional<double> groundCct_K;
  std::string groundWhy;
  /// Where the drawn light's level came from: "marker" (this or recent frames' cells), "clear-sky model" (the sky
  /// model's own absolute level: no cells measured yet).
  std::string levelSource;
  double levelScale = 1;  ///< the level applied to the sky model's sun and sky (luminous)
  double sunLux = 0;      ///< the drawn sun's illuminance on a plane facing it (lux); 0: overcast
  double skyLux = 0;      ///< the drawn sky's illuminance on the ground (lux)
  /// What the shadow catcher darkens the ground to in a find's shadow: E_sky / (E_sun·cos θ + E_sky), luminous.
  double shadowRatio = 1;
};

struct BackResult {
  Timestamp stamp;
  std::uint32_t sequence = 0;
  bool markerFound = false;
  std::optional<tracking::MarkerPose> marker;
  bool sunLit = false;     ///< drawn under a clear sky with the face's sun (else overcast)
  bool ephemeris = false;  ///< the sun's elevation was the astronomical one
  /// The face read diffuse light, the marker sunlight: the ephemeris's sun drawn (BackFrame::shadedSunFront).
  bool sunFromMarker = false;
  /// With a shaded sun offered: the marker's light over the geometric mean of the clear sky's sky-only and
  /// sun-plus-sky light on the ground (≥ 1: sunlit); NaN when not tested.
  double shadedSunTest = std::numeric_limits<double>::quiet_NaN();
  Vec3 sunMarker{0, 0, 1};  ///< the sun in the marker frame, when sunLit
  bool presented = false;   ///< the frame reached the output
  double ms = 0;            ///< wall time of the whole step (detect, track, draw, present)
  /// CPU time of the step on the calling thread (CLOCK_THREAD_CPUTIME_ID): the whole step's cost when the GL
  /// driver renders on that thread (Mesa llvmpipe with LP_NUM_THREADS=0), else all but the driver's own threads'.
  double cpuMs = 0;
  BackPhotometry photometry;         ///< how it was exposed (only with a marker: the find drawn)
  std::vector<std::string> leftOut;  ///< what the scene policy left out of this frame (scene::BackPlan::leftOut)
  std::string note;                  ///< why the marker or the light is missing, if one is; an output error
  /// The frame as drawn (BGR, the output's size), when captureNext() was called before this step and it was drawn;
  /// else empty. A failed read-back is said in `note`.
  cv::Mat drawn;
};

/// Threads: created, called and destroyed on the render thread only.
class BackStage {
 public:
  virtual ~BackStage() = default;
  /// One back frame drawn under `front` (the face light at its stamp, the daemon's LightHold: front-camera frame,
  /// turned by the device's rotation since it was read; null: no face light yet, or none within the hold).
  /// `sunElevation` (radians): the astronomical sun's, when the sun fusion found the face's light to be the sun —
  /// then the drawn sun keeps the face's azimuth (compass-free) at the ephemeris's elevation (gravity-referenced).
  [[nodiscard]] virtual BackResult process(const BackFrame& frame, const LightEstimate* front,
                                           std::optional<double> sunElevation) = 0;
  /// Where the frames go ("egl-surfaceless", "kms DSI-1", a test's name).
  [[nodiscard]] virtual std::string outputName() const = 0;
  /// The next process() also reads its drawn frame back into BackResult::drawn (a snapshot: one GPU→CPU copy).
  virtual void captureNext() = 0;
};

}  // namespace facelight::daemon
