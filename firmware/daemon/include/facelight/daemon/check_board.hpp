#pragma once
// facelightd --check-board FILE: every device the board file names, opened as the daemon opens it — one frame from
// each camera (and its rate over a short burst), a second of IMU samples, each GPIO line, the display's connector
// and render node — as a table (device, found, format, rate measured, permission) with, for what is missing, the
// fix in words (the group to join, a udev rule, a config.txt dtoverlay line on a Raspberry Pi). Bounded: each
// camera waits at most `frameTimeout`, the IMU `imuWindow`; nothing is retried.
//
// Threads: runs on the caller's thread; opens and closes everything itself.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "facelight/board/board_config.hpp"
#include "facelight/daemon/live_sources.hpp"

namespace facelight::daemon {

struct CheckRow {
  std::string device;      ///< "cameras.front", "imu", "gpio.buttons.record", "display", ...
  std::string node;        ///< the path or libcamera camera it names
  bool found = false;      ///< opened and answered
  std::string format;      ///< what it gives ("NV12 1280x720 stride 1280", "ICM-20948", "line 17", "800x480")
  std::string rate;        ///< measured ("29.97 fps", "224.8 Hz") or "-"
  std::string permission;  ///< "rw", "denied (group video)", "-" when there is nothing to open
  std::string fix;         ///< empty when found; else what to do, in words
  bool required = true;    ///< a missing optional row (none yet) would not fail the check
};

struct CheckOptions {
  CameraBackends backends;  ///< null: the kernel's V4L2 and libcamera itself (tests: the fakes)
  std::chrono::milliseconds frameTimeout{2000};
  std::chrono::milliseconds rateWindow{500};  ///< frames counted after the first, for the rate
  std::chrono::milliseconds imuWindow{1000};
  std::string sysfsDrm = "/sys/class/drm";  ///< connectors' status files
  std::string devDri = "/dev/dri";
};

struct CheckReport {
  std::vector<CheckRow> rows;
  std::vector<std::string> notes;  ///< lines after the table (the sandbox, the renderer)
  [[nodiscard]] bool ok() const;
  /// The table, then one "fix:" line per missing device, then the notes.
  [[nodiscard]] std::string text() const;
};

[[nodiscard]] CheckReport checkBoard(const board::BoardConfig& board, const CheckOptions& options = {});

/// Whether systemd runs as the init system here (/run/systemd/system exists: sd_booted()'s test).
[[nodiscard]] bool systemdRuns();

/// The unit's sandbox properties (systemd/facelightd.service's [Service] lines that restrict the process) as
/// systemd-run -p arguments, read from `unitFile`; empty when it cannot be read.
[[nodiscard]] std::vector<std::string> unitSandboxProperties(const std::string& unitFile);

/// facelightd --check-board FILE [--check-sandbox]: reads and parses the board file (exit 2 on its errors), prints
/// the report to stdout, exits 0 when every device answered, else 1. With `sandbox`, where systemd runs, then runs
/// the same check again as the service would run it: `systemd-run --wait --pipe` with the unit's sandbox properties
/// (User, groups, DevicePolicy/DeviceAllow, Protect*, MemoryDenyWriteExecute, ...) from the installed unit; where it
/// does not run (a container, this CI), it says so.
[[nodiscard]] int runCheckBoard(const std::string& boardFile, bool sandbox);

}  // namespace facelight::daemon
