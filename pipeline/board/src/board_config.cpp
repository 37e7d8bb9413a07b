#include "facelight/board/board_config.hpp"

#include <toml++/toml.h>

#include <Eigen/SVD>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <set>
#include <tuple>
#include <vector>

namespace facelight::board {
namespace {

/// Reads one board file; remembers the first error (with file:line:column and the dotted key) and turns every
/// later call into a no-op, so the parse reads as straight-line code.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[nodiscard]] bool failed() const { return error_.has_value(); }
  [[nodiscard]] const Error& error() const { return *error_; }

  void fail(const toml::source_region& where, const std::string& key, const std::string& what) {
    if (error_) return;
    std::string msg = file_;
    if (where.begin.line > 0) msg += ":" + std::to_string(where.begin.line) + ":" + std::to_string(where.begin.column);
    msg += ": key '" + key + "': " + what;
    error_ = makeError(msg);
  }

  static std::string join(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }

  const toml::table* table(const toml::table& parent, std::string_view key, const std::string& path) {
    if (failed()) return nullptr;
    const toml::node* n = parent.get(key);
    if (!n) {
      fail(parent.source(), join(path, key), "missing table [" + join(path, key) + "]");
      return nullptr;
    }
    if (!n->is_table()) {
      fail(n->source(), join(path, key), "must be a table");
      return nullptr;
    }
    return n->as_table();
  }

  const toml::node* node(const toml::table& t, std::string_view key, const std::string& path, bool required) {
    if (failed()) return nullptr;
    const toml::node* n = t.get(key);
    if (!n && required) fail(t.source(), join(path, key), "missing (required in [" + path + "])");
    return n;
  }

  std::string string(const toml::table& t, std::string_view key, const std::string& path, bool required = true) {
    const toml::node* n = node(t, key, path, required);
    if (!n) return {};
    if (!n->is_string()) {
      fail(n->source(), join(path, key), "must be a string");
      return {};
    }
    std::string s = **n->as_string();
    if (required && s.empty()) fail(n->source(), join(path, key), "must not be empty");
    return s;
  }

  std::int64_t integer(const toml::table& t, std::string_view key, const std::string& path, std::int64_t lo,
                       std::int64_t hi, std::int64_t fallback = 0, bool required = true) {
    const toml::node* n = node(t, key, path, required);
    if (!n) return fallback;
    if (!n->is_integer()) {
      fail(n->source(), join(path, key), "must be an integer");
      return fallback;
    }
    const std::int64_t v = **n->as_integer();
    if (v < lo || v > hi)
      fail(n->source(), join(path, key),
           std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }

  double number(const toml::table& t, std::string_view key, const std::string& path, double lo, double hi,
                double fallback = 0, bool required = true) {
    const toml::node* n = node(t, key, path, required);
    if (!n) return fallback;
    double v = 0;
    if (n->is_integer()) {
      v = static_cast<double>(**n->as_integer());
    } else if (n->is_floating_point()) {
      v = **n->as_floating_point();
    } else {
      fail(n->source(), join(path, key), "must be a number");
      return fallback;
    }
    if (!std::isfinite(v) || v < lo || v > hi)
      fail(n->source(), join(path, key),
           std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }

  bool boolean(const toml::table& t, std::string_view key, const std::string& path, bool fallback) {
    const toml::node* n = node(t, key, path, false);
    if (!n) return fallback;
    if (!n->is_boolean()) {
      fail(n->source(), join(path, key), "must be true or false");
      return fallback;
    }
    return **n->as_boolean();
  }

  /// An array of exactly `count` numbers.
  std::vector<double> numbers(const toml::node& n, const std::string& key, std::size_t count) {
    std::vector<double> out;
    if (failed()) return out;
    const toml::array* a = n.as_array();
    if (!a || a->size() != count) {
      fail(n.source(), key, "must be an array of " + std::to_string(count) + " numbers");
      return out;
    }
    for (const toml::node& e : *a) {
      if (e.is_integer()) {
        out.push_back(static_cast<double>(**e.as_integer()));
      } else if (e.is_floating_point()) {
        out.push_back(**e.as_floating_point());
      } else {
        fail(e.source(), key, "must contain only numbers");
        return {};
      }
      if (!std::isfinite(out.back())) {
        fail(e.source(), key, "must contain only finite numbers");
        return {};
      }
    }
    return out;
  }

  void allowOnly(const toml::table& t, const std::string& path, std::initializer_list<std::string_view> allowed) {
    if (failed()) return;
    const std::set<std::string_view> ok(allowed);
    for (const auto& [k, v] : t) {
      if (!ok.count(k.str())) {
        std::string list;
        for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(k.source().begin.line > 0 ? k.source() : v.source(), join(path, k.str()),
             "unknown key (allowed here: " + list + ")");
        return;
      }
    }
  }

 private:
  std::string file_;
  std::optional<Error> error_;
};

Iso3 readMount(Reader& r, const toml::table& parent, const std::string& path) {
  Iso3 t = Iso3::Identity();
  const toml::table* m = r.table(parent, "mount", path);
  if (!m) return t;
  const std::string mp = Reader::join(path, "mount");
  r.allowOnly(*m, mp, {"rotation", "rotation_wxyz", "translation_m"});
  const toml::node* rot = m->get("rotation");
  const toml::node* quat = m->get("rotation_wxyz");
  if (rot && quat) {
    r.fail(quat->source(), Reader::join(mp, "rotation_wxyz"), "give either rotation or rotation_wxyz, not both");
    return t;
  }
  if (rot) {
    const toml::array* rows = rot->as_array();
    if (!rows || rows->size() != 3) {
      r.fail(rot->source(), Reader::join(mp, "rotation"), "must be 3 rows of 3 numbers (row-major R_device_sensor)");
      return t;
    }
    Mat3 rm;
    for (int i = 0; i < 3; ++i) {
      const std::vector<double> row = r.numbers((*rows)[static_cast<std::size_t>(i)], Reader::join(mp, "rotation"), 3);
      if (r.failed()) return t;
      rm.row(i) << row[0], row[1], row[2];
    }
    const double orth = (rm * rm.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
    if (orth > 1e-6) {
      r.fail(rot->source(), Reader::join(mp, "rotation"),
             "is not orthonormal (max |RRᵀ − I| = " + std::to_string(orth) + ")");
      return t;
    }
    if (rm.determinant() < 0) {
      r.fail(rot->source(), Reader::join(mp, "rotation"), "is a reflection (det = −1): a left-handed frame");
      return t;
    }
    // Remove the rounding of a hand-written matrix: nearest rotation by SVD.
    Eigen::JacobiSVD<Mat3> svd(rm, Eigen::ComputeFullU | Eigen::ComputeFullV);
    t.linear() = svd.matrixU() * svd.matrixV().transpose();
  } else if (quat) {
    const std::vector<double> q = r.numbers(*quat, Reader::join(mp, "rotation_wxyz"), 4);
    if (r.failed()) return t;
    const Quat qq(q[0], q[1], q[2], q[3]);
    if (std::abs(qq.norm() - 1) > 1e-6) {
      r.fail(quat->source(), Reader::join(mp, "rotation_wxyz"),
             "is not a unit quaternion (|q| = " + std::to_string(qq.norm()) + ")");
      return t;
    }
    t.linear() = qq.normalized().toRotationMatrix();
  } else {
    r.fail(m->source(), Reader::join(mp, "rotation"), "missing: give rotation (3×3) or rotation_wxyz");
    return t;
  }
  const toml::node* tr = r.node(*m, "translation_m", mp, true);
  if (tr) {
    const std::vector<double> v = r.numbers(*tr, Reader::join(mp, "translation_m"), 3);
    if (!r.failed()) t.translation() = Vec3(v[0], v[1], v[2]);
    if (!r.failed() && t.translation().norm() > 1.0)
      r.fail(tr->source(), Reader::join(mp, "translation_m"),
             "is more than 1 m from the device origin (metres, not mm?)");
  }
  return t;
}

AxisMap readAxes(Reader& r, const toml::table& t, const std::string& path) {
  AxisMap map;
  const toml::node* n = r.node(t, "axes", path, true);
  if (!n) return map;
  const toml::array* a = n->as_array();
  std::array<std::string, 3> names;
  if (!a || a->size() != 3) {
    r.fail(n->source(), Reader::join(path, "axes"), "must be 3 strings such as [\"-y\", \"+x\", \"+z\"]");
    return map;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(*a)[i].is_string()) {
      r.fail((*a)[i].source(), Reader::join(path, "axes"), "must contain strings such as \"+x\"");
      return map;
    }
    names[i] = **(*a)[i].as_string();
  }
  Result<AxisMap> m = parseAxisMap(names);
  if (!m) {
    r.fail(n->source(), Reader::join(path, "axes"), m.error().message);
    return map;
  }
  return *m;
}

/// `[cameras.*.controls]`: exposure_us and gain "auto" or a number, white_balance "auto", kelvin (V4L2) or
/// [red, blue] gains (libcamera).
CameraControlsConfig readControls(Reader& r, const toml::table& cam, const std::string& camPath, bool lcam) {
  CameraControlsConfig c;
  const toml::node* n = r.node(cam, "controls", camPath, false);
  if (!n || r.failed()) return c;
  const std::string path = camPath + ".controls";
  if (!n->is_table()) {
    r.fail(n->source(), path, "must be a table");
    return c;
  }
  const toml::table& t = *n->as_table();
  r.allowOnly(t, path, {"exposure_us", "gain", "white_balance"});
  auto autoOr = [&](std::string_view key, double lo, double hi) -> std::optional<double> {
    const toml::node* v = t.get(key);
    if (!v || r.failed()) return std::nullopt;
    if (v->is_string() && **v->as_string() == "auto") return std::nullopt;
    if (!v->is_number()) {
      r.fail(v->source(), Reader::join(path, key), "must be \"auto\" or a number");
      return std::nullopt;
    }
    return r.number(t, key, path, lo, hi);
  };
  c.exposure_us = autoOr("exposure_us", 1, 10e6);
  c.gain = autoOr("gain", lcam ? 1.0 : 0.0, lcam ? 64.0 : 1e6);
  c.autoExposure = !c.exposure_us;
  if (!r.failed() && c.gain && c.autoExposure)
    r.fail(t.get("gain")->source(), path + ".gain", "a fixed gain needs a fixed exposure_us (the AE sets both)");
  if (const toml::node* wb = t.get("white_balance"); wb && !r.failed()) {
    const std::string key = path + ".white_balance";
    if (wb->is_string() && **wb->as_string() == "auto") {
    } else if (lcam && wb->is_array()) {
      const std::vector<double> g = r.numbers(*wb, key, 2);
      if (!r.failed() && (g[0] <= 0 || g[1] <= 0 || g[0] > 32 || g[1] > 32))
        r.fail(wb->source(), key, "red and blue gains must be in (0, 32]");
      if (!r.failed()) c.colourGains = std::array<double, 2>{g[0], g[1]};
    } else if (!lcam && wb->is_integer()) {
      c.whiteBalance_K = static_cast<int>(r.integer(t, "white_balance", path, 1000, 20000));
    } else {
      r.fail(wb->source(), key,
             lcam ? "must be \"auto\" or [red, blue] gains (libcamera 0.0.3 sets no colour temperature)"
                  : "must be \"auto\" or a colour temperature in kelvin");
    }
    c.autoWhiteBalance = !c.colourGains && !c.whiteBalance_K;
  }
  return c;
}

CameraConfig readCamera(Reader& r, const toml::table& cams, std::string_view which) {
  CameraConfig c;
  const std::string path = "cameras." + std::string(which);
  const toml::table* t = r.table(cams, which, "cameras");
  if (!t) return c;
  r.allowOnly(*t, path,
              {"node", "camera", "driver", "format", "width", "height", "fps", "calibration", "mount", "response",
               "f_number", "calibration_cds_m2", "colour", "controls"});
  c.driver = r.string(*t, "driver", path);
  if (!r.failed() && c.driver != "v4l2" && c.driver != "libcamera")
    r.fail(t->get("driver")->source(), path + ".driver", "\"" + c.driver + "\" is not one of v4l2, libcamera");
  // V4L2 names a device node; libcamera a camera (its id, sensor model or a part of its id), never a node.
  const bool lcam = c.driver == "libcamera";
  const char* other = lcam ? "node" : "camera";
  if (!r.failed() && t->contains(other))
    r.fail(t->get(other)->source(), path + "." + other,
           lcam ? "driver libcamera takes camera (its id, sensor model or a part of its id), not a node"
                : "driver v4l2 takes node (a /dev path), not a libcamera camera");
  if (lcam) {
    c.camera = r.string(*t, "camera", path);
  } else {
    c.node = r.string(*t, "node", path);
    if (!r.failed() && c.node.rfind("/dev/", 0) != 0)
      r.fail(t->get("node")->source(), path + ".node", "must be a device path under /dev/");
  }
  c.fourcc = r.string(*t, "format", path);
  if (!r.failed() && c.fourcc.size() != 4)
    r.fail(t->get("format")->source(), path + ".format", "\"" + c.fourcc + "\" is not a 4-character FourCC");
  c.width = static_cast<int>(r.integer(*t, "width", path, 16, 16384));
  c.height = static_cast<int>(r.integer(*t, "height", path, 16, 16384));
  if (!r.failed() && (c.width % 2 || c.height % 2))
    r.fail(t->get("width")->source(), path + ".width", "width and height must be even (chroma subsampling)");
  c.fps = r.number(*t, "fps", path, 0.1, 1000);
  c.calibration = r.string(*t, "calibration", path);
  if (!r.failed()) {
    const auto& p = c.calibration;
    const bool yaml = p.size() > 5 && (p.ends_with(".yaml") || p.ends_with(".yml"));
    if (!yaml) r.fail(t->get("calibration")->source(), path + ".calibration", "must name an OpenCV .yaml/.yml file");
  }
  c.T_device_camera = readMount(r, *t, path);
  if (t->contains("response")) {
    c.response = r.string(*t, "response", path);
    const std::string& v = c.response;
    bool ok = v == "srgb" || v == "linear" || v == "unknown";
    if (!ok && v.rfind("gamma ", 0) == 0) {
      char* end = nullptr;
      const double g = std::strtod(v.c_str() + 6, &end);
      ok = end && *end == '\0' && std::isfinite(g) && g >= 0.1 && g <= 10;
    }
    if (!r.failed() && !ok)
      r.fail(t->get("response")->source(), path + ".response",
             "\"" + v + "\" is not one of srgb, linear, \"gamma <0.1-10>\", unknown");
  }
  c.fNumber = r.number(*t, "f_number", path, 0.5, 64, 2.0, false);
  c.calibration_cds_m2 = r.number(*t, "calibration_cds_m2", path, 1e-6, 1e6, 1.2, false);
  c.colour = r.boolean(*t, "colour", path, false);
  c.controls = readControls(r, *t, path, lcam);
  return c;
}

int i2cAddress(Reader& r, const toml::table& t, const std::string& path) {
  // 7-bit addresses outside the reserved 0x00–0x07 and 0x78–0x7F blocks (I2C spec UM10204 §3.1.12).
  return static_cast<int>(r.integer(t, "address", path, 0x08, 0x77));
}

ImuConfig readImu(Reader& r, const toml::table& root) {
  ImuConfig imu;
  const toml::table* t = r.table(root, "imu", "");
  if (!t) return imu;
  if (const toml::node* chip = t->get("chip"); chip && chip->is_string() && **chip->as_string() == "none") {
    r.allowOnly(*t, "imu", {"chip"});  // no IMU: nothing else to say
    imu.chip = "none";
    return imu;
  }
  r.allowOnly(*t, "imu",
              {"bus", "address", "chip", "rate_hz", "accel_range_g", "gyro_range_dps", "axes", "magnetometer",
               "interrupt_line", "mount"});
  imu.bus = r.string(*t, "bus", "imu");
  if (!r.failed()) {
    const bool ok = imu.bus.rfind("/dev/i2c-", 0) == 0 && imu.bus.size() > 9 &&
                    imu.bus.find_first_not_of("0123456789", 9) == std::string::npos;
    if (!ok) r.fail(t->get("bus")->source(), "imu.bus", "\"" + imu.bus + "\" is not /dev/i2c-N");
  }
  imu.address = i2cAddress(r, *t, "imu");
  imu.chip = r.string(*t, "chip", "imu");
  if (!r.failed() && imu.chip != "icm20948" && imu.chip != "lsm6dsox" && imu.chip != "bno055")
    r.fail(t->get("chip")->source(), "imu.chip", "\"" + imu.chip + "\" is not one of icm20948, lsm6dsox, bno055, none");
  imu.rate_hz = r.number(*t, "rate_hz", "imu", 1, 8000);
  imu.accelRange_g = r.number(*t, "accel_range_g", "imu", 2, 16);
  imu.gyroRange_dps = r.number(*t, "gyro_range_dps", "imu", 125, 4000);
  imu.axes = readAxes(r, *t, "imu");
  imu.interruptLine = r.string(*t, "interrupt_line", "imu", false);
  if (const toml::node* m = r.node(*t, "magnetometer", "imu", false)) {
    if (!m->is_table()) {
      r.fail(m->source(), "imu.magnetometer", "must be a table");
    } else {
      const toml::table& mt = *m->as_table();
      r.allowOnly(mt, "imu.magnetometer", {"chip", "address", "axes"});
      MagnetometerConfig mag;
      mag.chip = r.string(mt, "chip", "imu.magnetometer");
      if (!r.failed() && mag.chip != "ak09916" && mag.chip != "lis3mdl")
        r.fail(mt.get("chip")->source(), "imu.magnetometer.chip",
               "\"" + mag.chip + "\" is not one of ak09916, lis3mdl");
      mag.address = i2cAddress(r, mt, "imu.magnetometer");
      mag.axes = readAxes(r, mt, "imu.magnetometer");
      imu.magnetometer = mag;
    }
  }
  if (!r.failed() && imu.chip == "icm20948" && (!imu.magnetometer || imu.magnetometer->chip != "ak09916"))
    r.fail(t->source(), "imu.magnetometer", "the ICM-20948 carries an AK09916: describe it in [imu.magnetometer]");
  imu.T_device_imu = readMount(r, *t, "imu");
  return imu;
}

GpioLineConfig readLine(Reader& r, const toml::node& n, const std::string& path, bool button) {
  GpioLineConfig l;
  if (!n.is_table()) {
    r.fail(n.source(), path, "must be a table { line = \"...\", active_low = ... }");
    return l;
  }
  const toml::table& t = *n.as_table();
  if (button) {
    r.allowOnly(t, path, {"line", "active_low", "debounce_ms"});
  } else {
    r.allowOnly(t, path, {"line", "active_low"});
  }
  l.line = r.string(t, "line", path);
  l.activeLow = r.boolean(t, "active_low", path, false);
  if (button) l.debounce_ms = r.number(t, "debounce_ms", path, 0, 1000, 20.0, false);
  return l;
}

GpioConfig readGpio(Reader& r, const toml::table& root) {
  GpioConfig g;
  const toml::table* t = r.table(root, "gpio", "");
  if (!t) return g;
  r.allowOnly(*t, "gpio", {"chip", "buttons", "leds"});
  g.chip = r.string(*t, "chip", "gpio");
  std::map<std::string, std::string> usedLines;  // line name → the key that uses it
  for (const auto& [group, required, isButton] :
       {std::tuple{"buttons", std::vector<std::string>{"calibrate", "snapshot", "record"}, true},
        std::tuple{"leds", std::vector<std::string>{"status"}, false}}) {
    const toml::table* gt = r.table(*t, group, "gpio");
    if (!gt) return g;
    const std::string gp = std::string("gpio.") + group;
    for (const auto& [k, v] : *gt) {
      const std::string key = gp + "." + std::string(k.str());
      GpioLineConfig line = readLine(r, v, key, isButton);
      if (r.failed()) return g;
      if (const auto [it, inserted] = usedLines.emplace(line.line, key); !inserted) {
        r.fail(v.source(), key + ".line", "line \"" + line.line + "\" is already used by " + it->second);
        return g;
      }
      (isButton ? g.buttons : g.leds)[std::string(k.str())] = line;
    }
    for (const std::string& name : required) {
      if (!(isButton ? g.buttons : g.leds).count(name)) {
        r.fail(gt->source(), gp + "." + name, "missing (required: the firmware binds it)");
        return g;
      }
    }
  }
  return g;
}

DisplayConfig readDisplay(Reader& r, const toml::table& root) {
  DisplayConfig d;
  const toml::table* t = r.table(root, "display", "");
  if (!t) return d;
  r.allowOnly(*t, "display", {"connector", "width", "height", "refresh_hz", "rotation_deg", "gpu"});
  d.connector = r.string(*t, "connector", "display");
  d.width = static_cast<int>(r.integer(*t, "width", "display", 16, 16384));
  d.height = static_cast<int>(r.integer(*t, "height", "display", 16, 16384));
  d.refresh_hz = r.number(*t, "refresh_hz", "display", 1, 1000);
  d.rotation_deg = static_cast<int>(r.integer(*t, "rotation_deg", "display", 0, 270, 0, false));
  if (!r.failed() && d.rotation_deg % 90 != 0)
    r.fail(t->get("rotation_deg")->source(), "display.rotation_deg", "must be 0, 90, 180 or 270");
  d.gpu = r.boolean(*t, "gpu", "display", true);
  return d;
}

QualityConfig readQuality(Reader& r, const toml::table& root) {
  QualityConfig q;
  const toml::node* n = r.node(root, "quality", "", false);
  if (!n) return q;  // absent: the default preset
  if (!n->is_table()) {
    r.fail(n->source(), "quality", "must be a table");
    return q;
  }
  const toml::table& t = *n->as_table();
  r.allowOnly(t, "quality", {"preset"});
  const toml::node* p = r.node(t, "preset", "quality", false);
  if (!p || r.failed()) return q;
  const std::string name = r.string(t, "preset", "quality");
  if (r.failed()) return q;
  if (const auto preset = parseQualityPreset(name))
    q.preset = *preset;
  else
    r.fail(p->source(), "quality.preset", "\"" + name + "\" is not one of " + qualityPresetNames());
  return q;
}

}  // namespace

const char* qualityPresetName(QualityPreset p) {
  switch (p) {
    case QualityPreset::Eco: return "eco";
    case QualityPreset::Default: return "default";
    case QualityPreset::Best: return "best";
  }
  return "?";
}

std::optional<QualityPreset> parseQualityPreset(std::string_view name) {
  for (QualityPreset p : kQualityPresets)
    if (name == qualityPresetName(p)) return p;
  return std::nullopt;
}

std::string qualityPresetNames() {
  std::string out;
  for (QualityPreset p : kQualityPresets) out += (out.empty() ? "" : ", ") + std::string(qualityPresetName(p));
  return out;
}

Mat3 AxisMap::matrix() const {
  Mat3 m = Mat3::Zero();
  for (int i = 0; i < 3; ++i) m(i, axis[static_cast<std::size_t>(i)]) = sign[static_cast<std::size_t>(i)];
  return m;
}

Result<AxisMap> parseAxisMap(const std::array<std::string, 3>& axes) {
  AxisMap m;
  std::array<bool, 3> used{false, false, false};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string& a = axes[i];
    if (a.size() != 2 || (a[0] != '+' && a[0] != '-') || a[1] < 'x' || a[1] > 'z')
      return makeError("\"" + a + "\" is not one of +x, -x, +y, -y, +z, -z");
    const int axis = a[1] - 'x';
    if (used[static_cast<std::size_t>(axis)]) return makeError("chip axis " + a.substr(1) + " is used twice");
    used[static_cast<std::size_t>(axis)] = true;
    m.axis[i] = axis;
    m.sign[i] = a[0] == '+' ? 1 : -1;
  }
  if (m.matrix().determinant() < 0) return makeError("the mapping is left-handed (det = −1): one sign is wrong");
  return m;
}

std::string BoardConfig::resolve(const std::string& relativePath) const {
  if (relativePath.empty() || relativePath.front() == '/') return relativePath;
  const auto slash = sourceName.find_last_of('/');
  return slash == std::string::npos ? relativePath : sourceName.substr(0, slash + 1) + relativePath;
}

Result<BoardConfig> parseBoardConfig(std::string_view tomlText, std::string_view sourceName) {
  const std::string file(sourceName);
  toml::table root;
  try {
    root = toml::parse(tomlText, sourceName);
  } catch (const toml::parse_error& e) {
    return makeError(file + ":" + std::to_string(e.source().begin.line) + ":" +
                     std::to_string(e.source().begin.column) + ": TOML syntax: " + std::string(e.description()));
  }
  Reader r(file);
  BoardConfig b;
  b.sourceName = file;
  r.allowOnly(root, "", {"schema", "name", "description", "cameras", "imu", "gpio", "display", "quality"});
  b.schema = static_cast<int>(r.integer(root, "schema", "", 1, 1));
  b.name = r.string(root, "name", "");
  b.description = r.string(root, "description", "", false);
  if (const toml::table* cams = r.table(root, "cameras", "")) {
    r.allowOnly(*cams, "cameras", {"front", "back"});
    b.front = readCamera(r, *cams, "front");
    b.back = readCamera(r, *cams, "back");
  }
  b.imu = readImu(r, root);
  b.gpio = readGpio(r, root);
  b.display = readDisplay(r, root);
  b.quality = readQuality(r, root);
  if (r.failed()) return r.error();
  return b;
}

}  // namespace facelight::board
