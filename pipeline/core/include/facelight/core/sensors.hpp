#pragma once
// Sensor sample value types shared by drivers (live and replay), the recorder and the motion pipeline.
// Units are SI and in the names; axes are the *device* frame after the board's axis mapping (x right, y up,
// z out of the screen towards the user, right-handed) unless a field says it is raw chip axes.
#include <cstdint>
#include <string>

#include "facelight/core/conventions.hpp"

namespace facelight {

struct ImuSample {
  Timestamp stamp;           ///< CLOCK_MONOTONIC time the sample was taken (data-ready edge or read time)
  Vec3 accel_mps2{0, 0, 0};  ///< specific force, m/s^2 (reads +9.81 on the axis pointing up at rest)
  Vec3 gyro_radps{0, 0, 0};  ///< angular rate, rad/s
  Vec3 mag_uT{0, 0, 0};      ///< magnetic flux density, microtesla
  bool hasAccel = false;
  bool hasGyro = false;
  bool hasMag = false;
  bool gyroSaturated = false;   ///< a gyro axis reached full scale
  bool accelSaturated = false;  ///< an accelerometer axis reached full scale
  double temperature_C = 0;
};

enum class GpioEdge : std::uint8_t { Rising, Falling };

struct GpioEvent {
  Timestamp stamp;   ///< kernel edge timestamp (CLOCK_MONOTONIC)
  std::string line;  ///< the board's name for the line ("calibrate", "snapshot", "record", ...)
  GpioEdge edge = GpioEdge::Rising;
};

}  // namespace facelight
