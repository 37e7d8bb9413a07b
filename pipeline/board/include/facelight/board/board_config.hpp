#pragma once
// One supported board (board/<name>.toml, schema in board/README.md) as a validated value type.
// Pure: the caller reads the file and passes its text and name; every error names the file, line and key.
//
// Frames: the device frame is the one in core/sensors.hpp (x right, y up, z out of the screen towards the user).
// Mounts are T_device_sensor (conventions.hpp: maps sensor-frame points into the device frame).
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::board {

/// A signed permutation from raw chip axes to the device axes: device[i] = sign[i] · chip[axis[i]].
struct AxisMap {
  std::array<int, 3> axis{0, 1, 2};
  std::array<int, 3> sign{1, 1, 1};
  [[nodiscard]] Mat3 matrix() const;  ///< M with v_device = M · v_chip (det +1, validated)
};

/// `[cameras.*.controls]`: automatic or fixed exposure, gain and white balance (absent: all automatic).
struct CameraControlsConfig {
  bool autoExposure = true;           ///< exposure_us = "auto" (gain then follows the AE too)
  std::optional<double> exposure_us;  ///< fixed exposure time, microseconds
  std::optional<double> gain;         ///< fixed gain: linear analogue gain (libcamera), device units (V4L2)
  bool autoWhiteBalance = true;       ///< white_balance = "auto"
  std::optional<int> whiteBalance_K;  ///< fixed colour temperature (V4L2 WHITE_BALANCE_TEMPERATURE)
  std::optional<std::array<double, 2>> colourGains;  ///< fixed red, blue gains (libcamera ColourGains)
};

struct CameraConfig {
  std::string node;    ///< V4L2 device node, e.g. /dev/video0 or a /dev/v4l/by-path link (driver v4l2)
  std::string driver;  ///< "v4l2" or "libcamera"
  std::string camera;  ///< libcamera camera: its id, sensor model (imx219) or a part of its id (driver libcamera)
  std::string fourcc;  ///< pixel format, 4 characters (YUYV, NV12, MJPG, ...)
  int width = 0;       ///< pixels
  int height = 0;
  double fps = 0;
  std::string calibration;  ///< OpenCV calibration YAML, resolved against the board file's folder
  Iso3 T_device_camera = Iso3::Identity();
  /// Photometry (docs/photometry.md §1, §8): the pixels' response "srgb", "linear", "gamma <γ>" (γ in [0.1, 10]) or
  /// "unknown" (the default: no absolute light is derived); the lens's f-number; the sensor constant C, the
  /// luminance·time/N² (cd·s/m²) that brings a unity-gain pixel to full scale (default 1.2: ISO 100, saturation-based).
  std::string response = "unknown";
  double fNumber = 2.0;
  double calibration_cds_m2 = 1.2;
  /// A colour sensor whose frames carry its colour (MJPEG, YUYV, NV12 from a Bayer sensor): the front camera's face
  /// then gives the light's colour (docs/photometry.md). Default false: a mono sensor's YUV has no chroma to read.
  bool colour = false;
  CameraControlsConfig controls;
  /// "the node" or "libcamera camera X" for messages.
  [[nodiscard]] std::string device() const { return driver == "libcamera" ? "libcamera camera " + camera : node; }
};

struct MagnetometerConfig {
  std::string chip;  ///< "ak09916" (inside the ICM-20948) or "lis3mdl"
  int address = 0;   ///< 7-bit I2C address
  AxisMap axes;      ///< raw magnetometer axes → device axes
};

struct ImuConfig {
  std::string bus;   ///< /dev/i2c-N
  int address = 0;   ///< 7-bit I2C address
  std::string chip;  ///< "icm20948", "lsm6dsox", "bno055", or "none" (no IMU: every other key absent)
  [[nodiscard]] bool present() const { return chip != "none"; }
  double rate_hz = 0;
  double accelRange_g = 0;
  double gyroRange_dps = 0;
  AxisMap axes;  ///< raw accel/gyro axes → device axes
  std::optional<MagnetometerConfig> magnetometer;
  std::string interruptLine;             ///< GPIO line name of the data-ready interrupt; empty: polled
  Iso3 T_device_imu = Iso3::Identity();  ///< residual mount rotation after `axes` (usually identity) + position
  /// Raw chip axes straight to the device frame: R_device_imu · axes.matrix().
  [[nodiscard]] Mat3 R_device_chip() const { return T_device_imu.linear() * axes.matrix(); }
};

struct GpioLineConfig {
  std::string line;  ///< the kernel's line name (gpioinfo)
  bool activeLow = false;
  double debounce_ms = 0;  ///< buttons only
};

struct GpioConfig {
  std::string chip;                               ///< gpiochip name or path
  std::map<std::string, GpioLineConfig> buttons;  ///< at least calibrate, snapshot, record
  std::map<std::string, GpioLineConfig> leds;     ///< at least status
};

struct DisplayConfig {
  std::string connector;  ///< DRM connector name (DSI-1, HDMI-A-1)
  int width = 0;
  int height = 0;
  double refresh_hz = 0;
  int rotation_deg = 0;  ///< 0, 90, 180, 270
  /// Whether the board has a GPU driver Mesa renders with (`gpu`, default true). False: Mesa falls back to llvmpipe,
  /// whose JIT needs writable+executable memory, so the service must run with MemoryDenyWriteExecute=no.
  bool gpu = true;
};

/// The unit's quality preset (`[quality] preset`, board/README.md): a named set of the daemon's knobs that trades the
/// world sun's accuracy against CPU (the table is firmware/daemon's presetKnobs; docs/daemon.md "Quality presets").
enum class QualityPreset : std::uint8_t { Eco, Default, Best };
inline constexpr std::array<QualityPreset, 3> kQualityPresets{QualityPreset::Eco, QualityPreset::Default,
                                                              QualityPreset::Best};
/// "eco", "default", "best".
[[nodiscard]] const char* qualityPresetName(QualityPreset p);
/// The preset of that exact (lower-case) name; nullopt for any other text.
[[nodiscard]] std::optional<QualityPreset> parseQualityPreset(std::string_view name);
/// The names in order for messages: "eco, default, best".
[[nodiscard]] std::string qualityPresetNames();

struct QualityConfig {
  QualityPreset preset = QualityPreset::Default;  ///< absent table or key: Default (today's behaviour)
};

struct BoardConfig {
  int schema = 1;
  std::string name;
  std::string description;
  std::string sourceName;  ///< the file name the config was parsed from
  CameraConfig front;
  CameraConfig back;
  ImuConfig imu;
  GpioConfig gpio;
  DisplayConfig display;
  QualityConfig quality;
  /// Calibration path of a camera resolved against the board file's folder (pure string work).
  [[nodiscard]] std::string resolve(const std::string& relativePath) const;
};

/// Parses and validates a board file's TOML text. `sourceName` (the path) is used in messages and to
/// resolve relative paths. Unknown keys are errors (a typo must not silently fall back to a default).
[[nodiscard]] Result<BoardConfig> parseBoardConfig(std::string_view tomlText, std::string_view sourceName);

/// Parses an axis mapping such as ["-y", "+x", "+z"] (device x, y, z in terms of chip axes).
[[nodiscard]] Result<AxisMap> parseAxisMap(const std::array<std::string, 3>& axes);

}  // namespace facelight::board
