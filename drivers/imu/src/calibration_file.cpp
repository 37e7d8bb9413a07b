#include "facelight/drivers/calibration_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace facelight::drivers {

Result<motion::UnitCalibration> loadCalibrationFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return makeError("imu calibration: cannot open " + path.string() + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return makeError("imu calibration: reading " + path.string() + " failed");
  return motion::parseCalibration(text.str(), path.string());
}

Status saveCalibrationFile(const std::filesystem::path& path, const motion::UnitCalibration& cal) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return makeError("imu calibration: cannot write " + tmp.string() + ": " + std::strerror(errno));
    out << motion::serializeCalibration(cal);
    out.flush();
    if (!out) return makeError("imu calibration: writing " + tmp.string() + " failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    return makeError("imu calibration: cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  return {};
}

}  // namespace facelight::drivers
