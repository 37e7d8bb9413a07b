#pragma once
// Reading and writing the per-unit IMU calibration file (format: motion::serializeCalibration). Writes are
// atomic (temporary file + rename), so a power cut never leaves half a calibration.
#include <filesystem>

#include "facelight/motion/calibration.hpp"

namespace facelight::drivers {

[[nodiscard]] Result<motion::UnitCalibration> loadCalibrationFile(const std::filesystem::path& path);
[[nodiscard]] Status saveCalibrationFile(const std::filesystem::path& path, const motion::UnitCalibration& cal);

}  // namespace facelight::drivers
