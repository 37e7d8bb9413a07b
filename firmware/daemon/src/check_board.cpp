#include "facelight/daemon/check_board.hpp"

#include <grp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "facelight/drivers/gpio.hpp"
#include "facelight/drivers/imu_source.hpp"

namespace facelight::daemon {

namespace fs = std::filesystem;

namespace {

std::string rateText(double hz, const char* unit) {
  if (!(hz > 0) || !std::isfinite(hz)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %s", hz, unit);
  return b;
}

std::string groupOf(const struct stat& st) {
  if (const group* g = ::getgrgid(st.st_gid)) return g->gr_name;
  return std::to_string(st.st_gid);
}

/// "rw", or why not with the node's group; sets *denied.
std::string permissionOf(const std::string& path, bool* denied, std::string* group = nullptr) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "-";
  const std::string g = groupOf(st);
  if (group) *group = g;
  if (::access(path.c_str(), R_OK | W_OK) == 0) return "rw (group " + g + ")";
  *denied = true;
  return "denied (group " + g + ")";
}

std::string joinFix(const std::string& group) {
  return "join group " + group + " (sudo usermod -aG " + group +
         " $USER, then log in again; the unit has SupplementaryGroups=video i2c gpio render)";
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

/// The sensor model a libcamera selector mentions ("imx219" in "i2c0mux/i2c@1/imx219"), else "<sensor>".
std::string modelIn(const std::string& selector) {
  for (const char* m : {"imx219", "imx708", "imx477", "imx296", "imx500", "ov5647"})
    if (selector.find(m) != std::string::npos) return m;
  return "<sensor: imx219, imx708, ...>";
}

/// cam0/cam1 from the part of a Pi's libcamera id a selector holds.
std::string connectorIn(const std::string& selector) {
  if (selector.find("i2c@88000") != std::string::npos || selector.find("i2c@0/") != std::string::npos) return "cam0";
  if (selector.find("i2c@80000") != std::string::npos || selector.find("i2c@1/") != std::string::npos) return "cam1";
  return "cam0|cam1";
}

CheckRow checkCamera(const board::BoardConfig& b, CameraSide side, const CheckOptions& o) {
  const bool front = side == CameraSide::Front;
  const board::CameraConfig& c = front ? b.front : b.back;
  CheckRow row;
  row.device = front ? "cameras.front" : "cameras.back";
  row.node = c.driver == "libcamera" ? "libcamera:" + c.camera : c.node;
  row.format = c.fourcc + " " + std::to_string(c.width) + "x" + std::to_string(c.height) + " asked";
  bool denied = false;
  std::string group = "video";
  if (c.driver == "v4l2" && !o.backends.v4l2) {
    if (!exists(c.node)) {
      row.permission = "-";
      row.fix = "no " + c.node +
                ": plug the camera in; `ls -l /dev/v4l/by-id/` lists the cameras' names (the board "
                "file's may be placeholders: put yours in)";
      return row;
    }
    row.permission = permissionOf(c.node, &denied, &group);
    if (denied) {
      row.fix = joinFix(group) + " (or a udev rule: SUBSYSTEM==\"video4linux\", GROUP=\"video\", MODE=\"0660\")";
      return row;
    }
  } else if (c.driver == "libcamera") {
    // libcamera opens /dev/media*, /dev/video*, /dev/v4l-subdev* and allocates from /dev/dma_heap/*.
    row.permission = "-";
    for (const char* p : {"/dev/media0", "/dev/dma_heap/linux,cma", "/dev/dma_heap/vidbuf_cached"}) {
      if (!exists(p)) continue;
      bool d = false;
      std::string g;
      const std::string perm = permissionOf(p, &d, &g);
      if (row.permission == "-" || d) row.permission = std::string(p) + " " + perm;
      if (d) {
        denied = true;
        group = g;
      }
    }
  } else {
    row.permission = "-";
  }
  auto cam = openCamera(b, side, o.backends);
  if (!cam) {
    row.fix = cam.error().message;
    return row;
  }
  drivers::FrameSource& src = **cam;
  if (Status s = src.start(); !s) {
    const std::string& m = s.error().message;
    if (c.driver == "libcamera") {
      const std::string model = modelIn(c.camera);
      row.fix = m +
                ". On a Raspberry Pi: check the ribbon cable; /boot/firmware/config.txt needs camera_auto_detect=1 "
                "(Pi 5, Camera Modules) or camera_auto_detect=0 with dtoverlay=" +
                model + "," + connectorIn(c.camera) +
                " (CM4, third-party modules), then reboot; `rpicam-hello --list-cameras` lists what libcamera sees";
      if (denied)
        row.fix +=
            "; " + joinFix(group) +
            " and let it read /dev/dma_heap (udev rule: SUBSYSTEM==\"dma_heap\", GROUP=\"video\", MODE=\"0660\")";
    } else if (m.find("Permission denied") != std::string::npos || m.find("EACCES") != std::string::npos) {
      row.fix = m + "; " + joinFix(group);
    } else {
      row.fix = m;
    }
    return row;
  }
  const auto t0 = std::chrono::steady_clock::now();
  drivers::NextFrame first = src.next(o.frameTimeout);
  while (first.status == drivers::NextStatus::Timeout && std::chrono::steady_clock::now() - t0 < o.frameTimeout)
    first = src.next(o.frameTimeout -
                     std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0));
  if (first.status != drivers::NextStatus::Frame) {
    row.fix = "it opened but gave no frame within " + std::to_string(o.frameTimeout.count()) + " ms" +
              (first.message.empty() ? std::string() : ": " + first.message) +
              " (another program using it? `fuser -v " + (c.driver == "v4l2" ? c.node : "/dev/video*") + "`)";
    src.stop();
    return row;
  }
  row.found = true;
  row.format = first.frame.format().describe();
  if (row.permission == "-" && c.driver == "v4l2") row.permission = "rw (the fake device)";
  const Timestamp firstStamp = first.frame.stamp();
  Timestamp lastStamp = firstStamp;
  first.frame.reset();
  int more = 0;
  const auto until = std::chrono::steady_clock::now() + o.rateWindow;
  while (std::chrono::steady_clock::now() < until) {
    drivers::NextFrame n = src.next(std::chrono::duration_cast<std::chrono::milliseconds>(o.rateWindow));
    if (n.status != drivers::NextStatus::Frame) break;
    lastStamp = n.frame.stamp();
    ++more;
  }
  const double span_s = std::chrono::duration<double>(lastStamp - firstStamp).count();
  row.rate = more > 0 && span_s > 0 ? rateText(more / span_s, "fps") : "-";
  src.stop();
  return row;
}

CheckRow checkImu(const board::BoardConfig& b, const CheckOptions& o) {
  CheckRow row;
  row.device = "imu";
  const board::ImuConfig& c = b.imu;
  if (!c.present()) {
    row.node = "-";
    row.found = true;
    row.format = "none (imu.chip = \"none\")";
    row.rate = "-";
    row.permission = "-";
    row.required = false;
    return row;
  }
  char addr[8];
  std::snprintf(addr, sizeof addr, "0x%02x", c.address);
  row.node = c.bus + " @" + addr;
  row.format = c.chip + " asked";
  if (!exists(c.bus)) {
    row.permission = "-";
    row.fix = "no " + c.bus +
              ": enable the bus (Raspberry Pi: dtparam=i2c_arm=on in /boot/firmware/config.txt, then reboot; "
              "elsewhere `modprobe i2c-dev`, and a USB-I2C adapter's bus number from `i2cdetect -l`)";
    return row;
  }
  bool denied = false;
  std::string group = "i2c";
  row.permission = permissionOf(c.bus, &denied, &group);
  if (denied) {
    row.fix = joinFix(group) + " (or a udev rule: SUBSYSTEM==\"i2c-dev\", GROUP=\"i2c\", MODE=\"0660\")";
    return row;
  }
  LiveHardware hw;
  auto imu = openImu(b, hw);
  if (!imu) {
    const std::string bus = c.bus.substr(c.bus.find_last_of('-') + 1);
    row.fix =
        imu.error().message + " (check the wiring and the address pin; `i2cdetect -y " + bus + "` shows who answers)";
    return row;
  }
  int samples = 0;
  Timestamp firstStamp, lastStamp;
  const auto until = std::chrono::steady_clock::now() + o.imuWindow;
  while (std::chrono::steady_clock::now() < until) {
    drivers::ImuRead r = (*imu)->next(std::chrono::milliseconds(100));
    if (r.status != drivers::ImuReadStatus::Sample) continue;
    if (samples == 0) firstStamp = r.sample.stamp;
    lastStamp = r.sample.stamp;
    ++samples;
  }
  row.format = (*imu)->describe();
  if (samples < 2) {
    row.fix = "the chip answered but gave " + std::to_string(samples) + " samples in " +
              std::to_string(o.imuWindow.count()) + " ms";
    return row;
  }
  row.found = true;
  row.rate = rateText((samples - 1) / std::chrono::duration<double>(lastStamp - firstStamp).count(), "Hz");
  return row;
}

std::vector<CheckRow> checkGpio(const board::BoardConfig& b) {
  std::vector<CheckRow> rows;
  const board::GpioConfig& g = b.gpio;
  const std::string chipPath = g.chip.rfind("/dev/", 0) == 0 ? g.chip : "/dev/" + g.chip;
  bool denied = false;
  std::string group = "gpio";
  const bool chipThere = exists(chipPath);
  const std::string perm = chipThere ? permissionOf(chipPath, &denied, &group) : "-";
  auto line = [&](const std::string& key, const board::GpioLineConfig& l, bool output) {
    CheckRow row;
    row.device = key;
    row.node = g.chip + ":" + l.line;
    row.permission = perm;
    row.rate = "-";
    if (!chipThere) {
      row.fix = "no " + chipPath +
                ": `gpiodetect` lists the chips and `gpioinfo` their lines' names; set gpio.chip (a Raspberry Pi "
                "5's header lines GPIO0..27 are the RP1's, chip label pinctrl-rp1: gpiochip4 before kernel 6.6.45, "
                "gpiochip0 after); a board without GPIO has no buttons or LED";
      return row;
    }
    if (denied) {
      row.fix = joinFix(group) +
                " (Debian has no gpio group: `groupadd gpio` and a udev rule /etc/udev/rules.d/60-gpio.rules: "
                "SUBSYSTEM==\"gpio\", KERNEL==\"gpiochip*\", GROUP=\"gpio\", MODE=\"0660\")";
      return row;
    }
    auto offset = drivers::findLinuxGpioLine(g.chip, l.line);
    if (!offset) {
      row.fix = offset.error().message + " (`gpioinfo " + g.chip + "` lists the lines' names)";
      return row;
    }
    if (output) {
      auto out = drivers::openLinuxGpioOutput(g.chip, *offset, l.activeLow, "facelight-check");
      if (!out) {
        row.fix = out.error().message + " (in use? `gpioinfo " + g.chip + "` shows the consumer)";
        return row;
      }
      row.format = "line " + std::to_string(*offset) + ", output (off)";
    } else {
      drivers::GpioLineRequest req;
      req.chip = g.chip;
      req.offsets = {*offset};
      auto in = drivers::openLinuxGpioInputs(req);
      if (!in) {
        row.fix = in.error().message + " (in use? `gpioinfo " + g.chip + "` shows the consumer)";
        return row;
      }
      auto level = (*in)->level(0);
      row.format = "line " + std::to_string(*offset) + ", input" +
                   (level ? (*level != l.activeLow ? " (pressed)" : " (released)") : std::string());
    }
    row.found = true;
    return row;
  };
  for (const auto& [name, l] : g.buttons) rows.push_back(line("gpio.buttons." + name, l, false));
  for (const auto& [name, l] : g.leds) rows.push_back(line("gpio.leds." + name, l, true));
  return rows;
}

std::vector<CheckRow> checkDisplay(const board::BoardConfig& b, const CheckOptions& o) {
  std::vector<CheckRow> rows;
  const board::DisplayConfig& d = b.display;
  CheckRow row;
  row.device = "display";
  row.node = d.connector;
  row.rate = "-";
  row.format = std::to_string(d.width) + "x" + std::to_string(d.height) + " asked";
  std::vector<std::string> connectors;
  std::string card, status;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(o.sysfsDrm, ec)) {
    const std::string n = e.path().filename().string();
    const auto dash = n.find('-');
    if (n.rfind("card", 0) != 0 || dash == std::string::npos) continue;
    const std::string conn = n.substr(dash + 1);
    connectors.push_back(conn);
    if (conn != d.connector) continue;
    card = n.substr(0, dash);
    std::ifstream in(e.path() / "status");
    std::getline(in, status);
    std::ifstream modes(e.path() / "modes");
    std::string mode;
    if (std::getline(modes, mode)) row.format = "first mode " + mode + " (" + row.format + ")";
  }
  std::sort(connectors.begin(), connectors.end());
  const bool dri = fs::exists(o.devDri, ec);
  if (!dri) {
    row.permission = "-";
    row.fix = "no " + o.devDri +
              " (no KMS driver): Raspberry Pi: dtoverlay=vc4-kms-v3d in /boot/firmware/config.txt (the 7\" DSI "
              "screen on a CM4 also dtoverlay=vc4-kms-dsi-7inch), then reboot; elsewhere the GPU's kernel driver";
    rows.push_back(row);
  } else if (card.empty()) {
    std::string list;
    for (const auto& c : connectors) list += (list.empty() ? "" : ", ") + c;
    row.permission = "-";
    row.fix = "no connector " + d.connector + " (there " + (list.empty() ? "is none" : "are: " + list) +
              "): set display.connector; a DSI screen needs its overlay (dtoverlay=vc4-kms-dsi-7inch)";
    rows.push_back(row);
  } else {
    bool denied = false;
    std::string group = "video";
    row.node = o.devDri + "/" + card + " " + d.connector;
    row.permission = permissionOf(o.devDri + "/" + card, &denied, &group);
    if (denied) {
      row.fix = joinFix(group);
    } else if (status != "connected") {
      row.fix = d.connector + " is " + (status.empty() ? "of unknown status" : status) + ": connect the screen";
    } else {
      row.found = true;
    }
    rows.push_back(row);
  }
  CheckRow gpu;
  gpu.device = "renderer";
  gpu.rate = "-";
  if (!d.gpu) {
    gpu.node = "-";
    gpu.found = true;
    gpu.format = "llvmpipe (display.gpu = false)";
    gpu.permission = "-";
  } else {
    gpu.node = o.devDri + "/renderD128";
    gpu.format = "GPU (display.gpu = true)";
    if (!exists(gpu.node)) {
      gpu.permission = "-";
      gpu.fix = "no render node " + gpu.node +
                ": the GPU's driver is not loaded (Raspberry Pi: dtoverlay=vc4-kms-v3d); or set display.gpu = false "
                "to draw with llvmpipe (then the unit needs MemoryDenyWriteExecute=no: board/README.md)";
    } else {
      bool denied = false;
      std::string group = "render";
      gpu.permission = permissionOf(gpu.node, &denied, &group);
      if (denied)
        gpu.fix = joinFix(group);
      else
        gpu.found = true;
    }
  }
  rows.push_back(gpu);
  return rows;
}

}  // namespace

bool CheckReport::ok() const {
  return std::all_of(rows.begin(), rows.end(), [](const CheckRow& r) { return r.found || !r.required; });
}

std::string CheckReport::text() const {
  const std::vector<std::string> head{"device", "node", "found", "format", "rate", "permission"};
  std::vector<std::vector<std::string>> cells{head};
  for (const auto& r : rows)
    cells.push_back({r.device, r.node, r.found ? "yes" : "MISSING", r.format, r.rate.empty() ? "-" : r.rate,
                     r.permission.empty() ? "-" : r.permission});
  std::vector<std::size_t> width(head.size(), 0);
  for (const auto& row : cells)
    for (std::size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  std::ostringstream out;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    for (std::size_t i = 0; i < cells[k].size(); ++i) {
      out << cells[k][i];
      if (i + 1 < cells[k].size()) out << std::string(width[i] - cells[k][i].size() + 2, ' ');
    }
    out << "\n";
    if (k == 0) {
      for (std::size_t i = 0; i < width.size(); ++i)
        out << std::string(width[i], '-') << (i + 1 < width.size() ? "  " : "");
      out << "\n";
    }
  }
  // One line per distinct fix, naming every device it fixes (four GPIO lines of one missing chip: one line).
  std::vector<std::pair<std::string, std::string>> fixes;  // devices, fix
  for (const auto& r : rows) {
    if (r.found || r.fix.empty()) continue;
    auto it = std::find_if(fixes.begin(), fixes.end(), [&](const auto& f) { return f.second == r.fix; });
    if (it == fixes.end())
      fixes.emplace_back(r.device, r.fix);
    else
      it->first += ", " + r.device;
  }
  if (!fixes.empty()) out << "\nto fix:\n";
  for (const auto& [devices, fix] : fixes) out << "  " << devices << ": " << fix << "\n";
  if (!notes.empty()) out << "\n";
  for (const auto& n : notes) out << "note: " << n << "\n";
  return out.str();
}

CheckReport checkBoard(const board::BoardConfig& board, const CheckOptions& options) {
  // libcamera's INFO lines would interleave with the table; its errors still show.
  if (!options.backends.libcamera) ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
  CheckReport r;
  r.rows.push_back(checkCamera(board, CameraSide::Front, options));
  r.rows.push_back(checkCamera(board, CameraSide::Back, options));
  r.rows.push_back(checkImu(board, options));
  for (auto& row : checkGpio(board)) r.rows.push_back(std::move(row));
  for (auto& row : checkDisplay(board, options)) r.rows.push_back(std::move(row));
  if (!board.display.gpu)
    r.notes.push_back(
        "display.gpu = false: Mesa draws with llvmpipe, whose JIT the unit's MemoryDenyWriteExecute=yes forbids: "
        "`systemctl edit facelightd` and add [Service] MemoryDenyWriteExecute=no (board/README.md)");
  return r;
}

bool systemdRuns() {
  struct stat st {};
  return ::lstat("/run/systemd/system", &st) == 0 && S_ISDIR(st.st_mode);
}

std::vector<std::string> unitSandboxProperties(const std::string& unitFile) {
  static const std::set<std::string> keys{"User",
                                          "Group",
                                          "SupplementaryGroups",
                                          "NoNewPrivileges",
                                          "ProtectSystem",
                                          "ProtectHome",
                                          "PrivateTmp",
                                          "PrivateNetwork",
                                          "ProtectKernelTunables",
                                          "ProtectKernelModules",
                                          "ProtectKernelLogs",
                                          "ProtectControlGroups",
                                          "ProtectClock",
                                          "ProtectHostname",
                                          "RestrictNamespaces",
                                          "RestrictRealtime",
                                          "RestrictSUIDSGID",
                                          "LockPersonality",
                                          "MemoryDenyWriteExecute",
                                          "RestrictAddressFamilies",
                                          "SystemCallArchitectures",
                                          "SystemCallFilter",
                                          "CapabilityBoundingSet",
                                          "DevicePolicy",
                                          "DeviceAllow",
                                          "UMask"};
  std::vector<std::string> out;
  std::ifstream in(unitFile);
  std::string line;
  bool service = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.front() == '[') service = line == "[Service]";
    const auto eq = line.find('=');
    if (!service || eq == std::string::npos || line.front() == '#') continue;
    if (keys.count(line.substr(0, eq))) out.push_back(line);
  }
  return out;
}

int runCheckBoard(const std::string& boardFile, bool sandbox) {
  std::ifstream in(boardFile);
  if (!in) {
    std::fprintf(stderr, "facelightd: --check-board: cannot open '%s'\n", boardFile.c_str());
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  auto board = board::parseBoardConfig(text.str(), boardFile);
  if (!board) {
    std::fprintf(stderr, "facelightd: %s\n", board.error().message.c_str());
    return 2;
  }
  const bool inner = std::getenv("FACELIGHT_CHECK_SANDBOXED") != nullptr;
  std::printf("facelightd --check-board %s: board \"%s\"%s\n\n", boardFile.c_str(), board->name.c_str(),
              inner ? " (under the unit's sandbox)" : "");
  CheckReport report = checkBoard(*board);
  if (sandbox && !inner) {
    if (!systemdRuns()) {
      report.notes.push_back(
          "systemd does not run here (no /run/systemd/system: a container or another init): the check under the "
          "unit's own sandbox (systemd-run with its properties) was not run");
    }
  }
  std::fputs(report.text().c_str(), stdout);
  std::printf("\n%s\n", report.ok() ? "every device answered" : "some devices are missing (see \"to fix\")");
  std::fflush(stdout);
  int rc = report.ok() ? 0 : 1;
  if (sandbox && !inner && systemdRuns()) {
    std::string unit;
    for (const char* u : {"/etc/systemd/system/facelightd.service", "/lib/systemd/system/facelightd.service"})
      if (exists(u)) {
        unit = u;
        break;
      }
    if (unit.empty()) {
      std::printf("\nnote: the unit is not installed (/lib/systemd/system/facelightd.service): no sandbox check\n");
      return rc;
    }
    std::error_code ec;
    const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
    const std::string abs = fs::absolute(boardFile, ec).string();
    std::string cmd = "systemd-run --wait --pipe --quiet --collect -E FACELIGHT_CHECK_SANDBOXED=1";
    auto quote = [](const std::string& v) {
      std::string q = "'";
      for (char ch : v) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      return q + "'";
    };
    for (const auto& p : unitSandboxProperties(unit)) cmd += " -p " + quote(p);
    // ProtectHome/ProtectSystem hide a board file under /home: read it where the unit would (e.g. /etc/facelight).
    cmd += " " + quote(self) + " --check-board " + quote(abs);
    std::printf("\nthe same check under the unit's sandbox (%s):\n%s\n\n", unit.c_str(), cmd.c_str());
    std::fflush(stdout);
    const int inner_rc = std::system(cmd.c_str());
    if (inner_rc != 0) rc = 1;
  }
  return rc;
}

}  // namespace facelight::daemon
