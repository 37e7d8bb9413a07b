#pragma once
// A camera's photometry and one frame's recorded exposure: what the front path needs for absolute light and the back
// path for drawing the find as the back camera exposed the ground (docs/photometry.md).
#include <cstdint>
#include <optional>
#include <string>

#include "facelight/core/result.hpp"
#include "facelight/photometry/exposure.hpp"
#include "facelight/photometry/face_light.hpp"
#include "facelight/photometry/response.hpp"

namespace facelight::daemon {

/// A camera's photometry (board keys response, f_number, calibration_cds_m2, or a replay's metadata): the front's
/// turns the shading fit's relative intensity into lux (photometry::absoluteFaceLight), the back's draws the find as
/// the back camera exposed the ground (back_path.hpp). Without a known response the
/// light stays relative and the log says why.
struct CameraPhotometry {
  std::optional<photometry::PixelEncoding> encoding;  ///< nullopt: the response is unknown
  double fNumber = 2.0;
  photometry::SensorCalibration calibration{1.2};
  photometry::AlbedoPrior albedo;
  photometry::SkinColourPrior skin;
  bool colour = false;     ///< a colour front camera (its frames' WB gains un-balance the light's RGB)
  std::string source;      ///< where it came from ("board devkit", "the recording's metadata")
  std::string unknownWhy;  ///< with no encoding: why ("board devkit: response unknown")
};

/// From the board's keys (board/README.md): response "srgb", "linear", "gamma <γ>" or "unknown" (→ no encoding and
/// `unknownWhy`), 8-bit codes. Errors: an unparsable response, an f-number or calibration that is not finite and > 0.
[[nodiscard]] Result<CameraPhotometry> cameraPhotometryFromKeys(const std::string& response, double fNumber,
                                                                double calibration_cds_m2, const std::string& source,
                                                                const std::string& camera = "front");

/// One frame's exposure as its controls recorded it (drivers::FrameControls, field by field).
struct FrameExposure {
  std::optional<std::int32_t> exposure_us;
  std::optional<double> analogueGain;
  std::optional<std::int32_t> whiteBalance_K;
};

}  // namespace facelight::daemon
