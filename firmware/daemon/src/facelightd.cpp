// facelightd: the unit's daemon. Live, from the board file (both cameras over V4L2, IMU over I2C, the display over
// KMS), or as a hardware-in-the-loop replay of a recording (its front and back streams and IMU samples through the
// same threads):
//   facelightd --board /etc/facelight/board.toml --site 37.97,23.72
//   facelightd --replay run-0042.flrec --replay-utc 2026-06-21T09:30:00Z --site 37.97,23.72 --log-json out.jsonl
//   facelightd --replay run-0042.flrec --output surfaceless:/tmp/frames --marker 0,0.16 --find arch
// Threads: daemon.hpp. This (main) thread is the supervisor: signals through signalfd, the systemd notifications
// (READY after the first estimate and, with a back path, the first frame shown; WATCHDOG only while every worker
// beats, STATUS, STOPPING) and the shutdown.
#include <fcntl.h>
#include <poll.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "facelight/board/board_config.hpp"
#include "facelight/core/sync.hpp"
#include "facelight/daemon/back_path.hpp"
#include "facelight/daemon/check_board.hpp"
#include "facelight/daemon/daemon.hpp"
#include "facelight/daemon/diagnostics.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/daemon/json_text.hpp"
#include "facelight/daemon/live_sources.hpp"
#include "facelight/daemon/notify.hpp"
#include "facelight/daemon/panel.hpp"
#include "facelight/daemon/quality_preset.hpp"
#include "facelight/drivers/buttons.hpp"
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/gpio.hpp"
#include "facelight/drivers/recording/imu_replay_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/install_paths.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/version.hpp"

namespace {

using namespace facelight;

int fail(const std::string& message) {
  std::fprintf(stderr, "facelightd: %s\n", message.c_str());
  return 1;
}

/// A command line facelightd cannot take (CLI11's refusals, a number out of its range): exit status 2.
int usage(const std::string& message) {
  std::fprintf(stderr, "facelightd: %s\n", message.c_str());
  return 2;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

/// A number of the command line in [lo, hi] (NaN and the infinities never are); else the message naming the option.
std::optional<std::string> outOfRange(const std::string& option, double v, double lo, double hi, const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return std::nullopt;
  return option + " " + number(v) + ": wants a finite number in [" + number(lo) + ", " + number(hi) + "]" + unit;
}

/// A whole number of the command line in [lo, hi], decimal digits only: CLI11 reads unsigned options with strtoull,
/// which takes "-1" as 2^64 - 1 and saturates what is too big.
template <typename T>
std::optional<std::string> wholeNumber(const std::string& option, const std::string& text, std::uint64_t lo,
                                       std::uint64_t hi, const char* unit, T& out) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || v < lo || v > hi)
    return option + " '" + text + "': wants a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "]" + unit;
  out = static_cast<T>(v);
  return std::nullopt;
}

/// The installed /usr/share/facelight/face_model.flfm; the checkout's assets/ when run from the build tree.
std::string defaultFaceModel() { return (facelight_build_paths::dataDir() / "face_model.flfm").string(); }

std::string defaultSocket() {
  if (const char* d = std::getenv("RUNTIME_DIRECTORY"); d && *d) return std::string(d) + "/diag.sock";
  return "/run/facelight/diag.sock";
}

// One JSON line per estimate: the HIL log a test or a person compares against the recording's truth. Appended to
// (O_APPEND), each line handed to the kernel whole by write(2), every write checked: a line the disk does not take
// is lost, said once on stderr and counted (facelightd then exits 3), and the part of it that was written is cut off
// again so the file keeps whole lines (where it cannot be, not a regular file, nothing more is written).
class JsonLog {
 public:
  /// `preset`: the quality preset's name, in every line (`"preset"`, as the status has it).
  JsonLog(std::string path, std::string preset)
      : path_(std::move(path)),
        preset_(std::move(preset)),
        fd_(::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | O_NOCTTY, 0644)),
        openErrno_(errno) {}
  /// Why the file could not be opened; nullopt when it was.
  [[nodiscard]] std::optional<std::string> openError() const {
    if (fd_.valid()) return std::nullopt;
    return std::strerror(openErrno_);
  }
  void write(const daemon::FrontResult& r) { write(daemon::estimateJson(r)); }
  void write(nlohmann::json j) {
    j["preset"] = preset_;
    writeLine(daemon::dumpJson(j));
  }
  void writeLine(const std::string& text) FL_EXCLUDES(mutex_) {  // the estimation and the render threads both write
    const std::string line = text + '\n';
    Lock lock(mutex_);
    ++lines_;
    if (broken_) {
      ++lost_;
      return;
    }
    std::size_t written = 0;
    while (written < line.size()) {
      const ssize_t n = ::write(fd_.get(), line.data() + written, line.size() - written);
      if (n > 0) {
        written += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        lose(n < 0 ? errno : ENOSPC, written);
        return;
      }
    }
  }
  /// The lines written and lost so far (read at the end, when no thread writes any more).
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> linesAndLost() FL_EXCLUDES(mutex_) {
    Lock lock(mutex_);
    return {lines_, lost_};
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  void lose(int err, std::size_t partial) FL_REQUIRES(mutex_) {
    if (++lost_ == 1)
      std::fprintf(stderr,
                   "facelightd: --log-json '%s': %s: a line lost (lost lines are counted; the exit status will be "
                   "3)\n",
                   path_.c_str(), std::strerror(err));
    if (partial == 0) return;
    const off_t end = ::lseek(fd_.get(), 0, SEEK_CUR);  // O_APPEND: the end of what was just written
    if (end < static_cast<off_t>(partial) || ::ftruncate(fd_.get(), end - static_cast<off_t>(partial)) != 0) {
      broken_ = true;  // a cut line stays in the file: write no more after it
      std::fprintf(stderr, "facelightd: --log-json '%s': a line cut short; nothing more is written\n", path_.c_str());
    }
  }

  const std::string path_;
  const std::string preset_;
  const drivers::UniqueFd fd_;
  const int openErrno_;
  Mutex mutex_;
  std::uint64_t lines_ FL_GUARDED_BY(mutex_) = 0;
  std::uint64_t lost_ FL_GUARDED_BY(mutex_) = 0;
  bool broken_ FL_GUARDED_BY(mutex_) = false;
};

// The board's buttons and status LED, opened by line name. Whatever cannot be opened is left out with a message.
struct PanelHardware {
  drivers::MonotonicClock clock;
  std::unique_ptr<drivers::GpioInputs> inputs;
  std::unique_ptr<drivers::Buttons> buttons;
  std::unique_ptr<drivers::GpioOutput> ledLine;
  std::unique_ptr<drivers::StatusLed> led;
};

void openPanel(const board::BoardConfig& b, PanelHardware& p) {
  const board::GpioConfig& g = b.gpio;
  if (g.chip.empty()) return;
  drivers::GpioLineRequest req;
  req.chip = g.chip;
  std::vector<drivers::ButtonSpec> specs;
  double debounce_ms = 20;
  for (const auto& [name, line] : g.buttons) {
    auto offset = drivers::findLinuxGpioLine(g.chip, line.line);
    if (!offset) {
      std::fprintf(stderr, "facelightd: %s: button %s: %s; buttons left out\n", b.sourceName.c_str(), name.c_str(),
                   offset.error().message.c_str());
      specs.clear();
      break;
    }
    req.offsets.push_back(*offset);
    specs.push_back({name, line.activeLow});
    debounce_ms = std::max(debounce_ms, line.debounce_ms);
  }
  if (!specs.empty()) {
    auto in = drivers::openLinuxGpioInputs(req);
    if (in) {
      auto buttons = drivers::Buttons::open(**in, p.clock, specs,
                                            std::chrono::microseconds(static_cast<std::int64_t>(debounce_ms * 1000)));
      if (buttons) {
        p.inputs = std::move(*in);
        p.buttons = std::move(*buttons);
      } else {
        std::fprintf(stderr, "facelightd: buttons left out: %s\n", buttons.error().message.c_str());
      }
    } else {
      std::fprintf(stderr, "facelightd: buttons left out: %s\n", in.error().message.c_str());
    }
  }
  if (auto it = g.leds.find("status"); it != g.leds.end()) {
    auto offset = drivers::findLinuxGpioLine(g.chip, it->second.line);
    auto out = offset ? drivers::openLinuxGpioOutput(g.chip, *offset, it->second.activeLow)
                      : Result<std::unique_ptr<drivers::GpioOutput>>(offset.error());
    if (out) {
      p.ledLine = it->second.activeLow ? std::make_unique<daemon::ActiveLowOutput>(std::move(*out)) : std::move(*out);
      p.led = std::make_unique<drivers::StatusLed>(*p.ledLine);
    } else {
      std::fprintf(stderr, "facelightd: status LED left out: %s\n", out.error().message.c_str());
    }
  }
}

Result<daemon::Site> parseSite(const std::vector<double>& v) {
  if (v.size() < 2 || v.size() > 3) return makeError("--site wants LAT,LON[,ELEVATION_M]");
  daemon::Site s{v[0], v[1], v.size() == 3 ? v[2] : 0.0};
  if (!(std::abs(s.latitude_deg) <= 90) || !(std::abs(s.longitude_deg) <= 180) || !(std::abs(s.elevation_m) < 9000))
    return makeError("--site " + number(s.latitude_deg) + "," + number(s.longitude_deg) + "," + number(s.elevation_m) +
                     ": latitude must be in [-90, 90] and longitude in [-180, 180] degrees, elevation in (-9000, "
                     "9000) m");
  return s;
}

/// --marker ID,SIZE_M (or the recording's marker): a tag36h11 id (the family has 587) and its edge, finite.
std::optional<std::string> markerProblem(const std::vector<double>& m) {
  if (m.size() == 2 && m[0] >= 0 && m[0] <= 586 && m[0] == std::floor(m[0]) && m[1] > 0 && m[1] <= 100)
    return std::nullopt;
  return "--marker wants ID,SIZE_M (a tag36h11 id in [0, 586] and its black square's edge in metres, in (0, 100])";
}

// What the back path needs besides its camera; turned into the render thread's factory by backStageFactory().
struct BackOptions {
  std::string output;  ///< kms | surfaceless[:DIR] | none
  std::string kmsConnector;
  std::string markerLayoutFile;
  std::vector<double> marker{0, 0.16};  ///< ID, SIZE_M of a single tag36h11
  /// --find: each a site model, a .flprt or a find.toml
  std::vector<std::string> finds{"column_drum"};
  std::string calibrationFile;          ///< OpenCV YAML; empty: a nominal 60° pinhole (said on stderr)
  int width = 0, height = 0;            ///< the back frames' size (the board's, or the recording's back stream)
  daemon::PresetKnobs knobs;            ///< the quality preset's (quality_preset.hpp)
  int samples = 1;                      ///< --samples: the renderer's samples per pixel (gl::RendererOptions::samples)
  daemon::CameraPhotometry photometry;  ///< the back camera's (board cameras.back, or the recording's metadata)
  std::optional<std::array<double, 2>> colourGains;  ///< the back camera's fixed red, blue gains, if any
};

/// A whole text file (the board file, a tag layout, a calibration); nullopt when it cannot be opened or read.
std::optional<std::string> readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return text.str();
}

// What a recording's metadata (its first metadata record) tells a replay. Absent keys stay unset; a key that is there
// but wrong is an error naming the recording and the key.
struct RecordingMeta {
  std::optional<board::BoardConfig> board;
  std::optional<daemon::Site> site;
  std::optional<geo::CivilTime> startUtc;
  std::optional<Timestamp> startStamp;
  std::optional<double> frontGamma;
  std::optional<daemon::CameraPhotometry> frontPhotometry;  // cameras.front.response, f_number, calibration_cds_m2
  std::optional<daemon::CameraPhotometry> backPhotometry;   // cameras.back.response, ...
  std::vector<std::string> finds;                           // site model names, or files resolved against the folder
  std::string backCalibration;                              // resolved against the recording's folder
  std::string faceModel;                                    // likewise
  std::optional<std::vector<double>> marker;
};

Result<RecordingMeta> recordingMetadata(const drivers::recording::RecordingReader& reader, const std::string& file) {
  RecordingMeta m;
  const auto text = reader.metadata();
  if (!text) return m;
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (!j.is_object()) return m;  // a recording's metadata need not be ours (facelight-record --metadata)
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  auto bad = [&](const std::string& key, const std::string& why) {
    return makeError(file + ": metadata " + key + ": " + why);
  };
  try {
    if (j.contains("board_toml") && j["board_toml"].is_string()) {
      auto b = board::parseBoardConfig(j["board_toml"].get<std::string>(), file + " (board_toml)");
      if (!b) return b.error();
      m.board = std::move(*b);
    }
    if (j.contains("site") && j["site"].is_object()) {
      const auto& s = j["site"];
      daemon::Site site;
      site.latitude_deg = s.at("latitude_deg").get<double>();
      site.longitude_deg = s.at("longitude_deg").get<double>();
      site.elevation_m = s.value("elevation_m", 0.0);
      if (!(std::abs(site.latitude_deg) <= 90 && std::abs(site.longitude_deg) <= 180 &&
            std::abs(site.elevation_m) < 9000))
        return bad("site", "out of range");
      m.site = site;
    }
    if (j.contains("started") && j["started"].is_object() && j["started"].contains("utc")) {
      auto t = geo::parseIso8601(j["started"]["utc"].get<std::string>());
      if (!t) return bad("started.utc", t.error().message);
      m.startUtc = *t;
      m.startStamp = Timestamp{Duration(j["started"].at("stamp_ns").get<std::int64_t>())};
    }
    if (j.contains("cameras") && j["cameras"].is_object()) {
      const auto& c = j["cameras"];
      if (c.contains("front") && c["front"].contains("gamma")) {
        const double g = c["front"]["gamma"].get<double>();
        if (!(g >= 0.5 && g <= 4)) return bad("cameras.front.gamma", "outside [0.5, 4]");
        m.frontGamma = g;
      }
      if (c.contains("front") && c["front"].contains("response")) {
        const auto& f = c["front"];
        auto p = daemon::cameraPhotometryFromKeys(f["response"].get<std::string>(), f.value("f_number", 2.0),
                                                  f.value("calibration_cds_m2", 1.2), "the recording's metadata");
        if (!p) return bad("cameras.front", p.error().message);
        p->colour = f.value("colour", false);
        m.frontPhotometry = std::move(*p);
      }
      if (c.contains("back") && c["back"].contains("response")) {
        const auto& b = c["back"];
        auto p =
            daemon::cameraPhotometryFromKeys(b["response"].get<std::string>(), b.value("f_number", 2.0),
                                             b.value("calibration_cds_m2", 1.2), "the recording's metadata", "back");
        if (!p) return bad("cameras.back", p.error().message);
        m.backPhotometry = std::move(*p);
      }
      if (c.contains("back") && c["back"].contains("calibration"))
        m.backCalibration = (dir / c["back"]["calibration"].get<std::string>()).string();
    }
    if (j.contains("finds") && j["finds"].is_array())
      for (const auto& f : j["finds"]) {
        const std::string name = f.get<std::string>();
        const bool isFile = name.ends_with(".toml") || name.ends_with(".flprt");
        m.finds.push_back(isFile ? (dir / name).string() : name);
      }
    if (j.contains("face_model") && j["face_model"].is_string())
      m.faceModel = (dir / j["face_model"].get<std::string>()).string();
    if (j.contains("marker") && j["marker"].is_object())
      m.marker = std::vector<double>{j["marker"].at("id").get<double>(), j["marker"].at("size_m").get<double>()};
  } catch (const nlohmann::json::exception& e) {
    return makeError(file + ": metadata: " + e.what());
  }
  return m;
}

// The render thread's factory: settings checked here, on the supervisor (bad arguments fail before any thread).
Result<std::function<Result<std::unique_ptr<daemon::BackStage>>()>> backStageFactory(
    const BackOptions& o, int w, int h, const daemon::FrontPathSettings& front) {
  daemon::BackPathSettings bs;
  bs.T_device_front = front.T_device_front;
  bs.T_device_back = front.T_device_back;
  bs.scenePolicy = front.scenePolicy;
  bs.detector.decimate = o.knobs.tagDecimate;
  bs.bakeBand = o.knobs.bakeBand;
  bs.bakeSamples = o.knobs.bakeSamples;
  bs.renderer.maxBand = o.knobs.renderBand;
  bs.renderer.shadowMapSize = o.knobs.shadowMapSize;
  if (o.samples < 1 || o.samples > 16) return makeError("--samples " + std::to_string(o.samples) + ": 1 to 16");
  bs.renderer.samples = o.samples;
  bs.photometry = o.photometry;
  if (o.colourGains) bs.whiteBalance = photometry::WhiteBalanceGains{(*o.colourGains)[0], (*o.colourGains)[1]};
  if (bs.photometry.encoding)
    std::fprintf(stderr, "facelightd: the back camera's response %s (%s): the find drawn through its exposure\n",
                 bs.photometry.encoding->response.describe().c_str(), bs.photometry.source.c_str());
  else
    std::fprintf(stderr, "facelightd: the find tone mapped alone (Reinhard): %s\n", bs.photometry.unknownWhy.c_str());
  if (o.finds.size() == 1) bs.model = o.finds[0];  // one find: as always (at the marker's origin, or its toml's pose)
  if (o.finds.size() != 1 || o.finds[0].ends_with(".toml")) bs.finds = o.finds;
  const std::vector<std::string> names = gl::siteModelNames();
  for (const auto& f : o.finds)
    if (std::find(names.begin(), names.end(), f) == names.end() && !std::filesystem::is_regular_file(f))
      return makeError("--find '" + f + "': neither a site model (column_drum, arch, wall_stretch) nor a file");
  if (!o.markerLayoutFile.empty()) {
    const auto text = readText(o.markerLayoutFile);
    if (!text) return makeError("--marker-layout '" + o.markerLayoutFile + "': cannot read");
    auto layout = tracking::parseTagLayoutToml(*text, o.markerLayoutFile);
    if (!layout) return layout.error();
    bs.layout = *layout;
  } else {
    if (auto problem = markerProblem(o.marker)) return makeError(*problem);
    bs.layout = tracking::singleTagLayout(static_cast<int>(o.marker[0]), o.marker[1]);
  }
  bs.detector.family = bs.layout.family;
  if (w <= 0 || h <= 0) return makeError("back camera: the frame size is not known");
  if (o.calibrationFile.empty()) {
    bs.camera = tracking::pinholeFromFov(w, h, degToRad(60));
    std::fprintf(stderr, "facelightd: no back-camera calibration: a nominal 60° pinhole at %dx%d\n", w, h);
  } else {
    const auto text = readText(o.calibrationFile);
    if (!text) return makeError("back-camera calibration '" + o.calibrationFile + "': cannot read");
    auto cam = tracking::parseCalibrationYaml(*text, o.calibrationFile);
    if (!cam) return cam.error();
    bs.camera = cam->width == w && cam->height == h ? *cam : cam->scaledTo(w, h);
  }
  const std::string kind = o.output.substr(0, o.output.find(':'));
  std::optional<std::filesystem::path> record;
  if (kind == "surfaceless" && o.output.size() > kind.size()) {
    record = o.output.substr(kind.size() + 1);
    std::error_code ec;
    std::filesystem::create_directories(*record, ec);
    if (ec) return makeError("--output: cannot create '" + record->string() + "': " + ec.message());
  }
  if (kind != "kms" && kind != "surfaceless") return makeError("--output: kms, surfaceless[:DIR] or none");
  const std::string connector = o.kmsConnector;
  return std::function<Result<std::unique_ptr<daemon::BackStage>>()>(
      [bs, kind, record, connector, w, h]() -> Result<std::unique_ptr<daemon::BackStage>> {
        std::unique_ptr<output::Output> out;
        if (kind == "kms") {
          output::KmsOptions ko;
          ko.connector = connector;
          auto k = output::KmsOutput::create(ko);
          if (!k) return makeError("display: " + k.error().message);
          out = std::move(*k);
        } else {
          output::SurfacelessOptions so;
          so.width = w;
          so.height = h;
          so.recordDirectory = record;
          so.readBack = record.has_value();
          auto sl = output::SurfacelessOutput::create(so);
          if (!sl) return makeError("output: " + sl.error().message);
          out = std::move(*sl);
        }
        auto p = daemon::BackPath::create(bs, std::move(out));
        if (!p) return p.error();
        return std::unique_ptr<daemon::BackStage>(std::move(*p));
      });
}

/// A button's slow answer (the snapshot waits up to 2 s for frames, a recording's stop for the disk to take what is
/// queued) runs off the panel thread, so the LED keeps its steps. One at a time per button: a press while the last
/// one runs is logged and ignored (a start cannot race the stop before it). The destructor waits for the last.
class ButtonJob {
 public:
  void run(const char* button, std::function<std::string()> job) {
    if (done_.valid() && done_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      std::fprintf(stderr, "facelightd: button %s: still busy with the last press\n", button);
      return;
    }
    done_ = std::async(std::launch::async, [button, job = std::move(job)] {
      std::fprintf(stderr, "facelightd: button %s: %s\n", button, job().c_str());
    });
  }

 private:
  std::future<void> done_;
};

}  // namespace

int main(int argc, char** argv) {
  // Signals arrive through a signalfd read by this thread only, blocked from main's first instruction: before any
  // thread exists (each inherits the mask) and before the slow start (the face and landmark models take ~1 s), so a
  // SIGTERM at any moment of the start stays pending in the signalfd and ends the main loop cleanly.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  if (pthread_sigmask(SIG_BLOCK, &signals, nullptr) != 0) return fail("cannot block signals");
  drivers::UniqueFd sigfd(::signalfd(-1, &signals, SFD_CLOEXEC | SFD_NONBLOCK));
  if (!sigfd.valid()) return fail("signalfd failed");
  std::signal(SIGPIPE, SIG_IGN);
  // SIGUSR1 and SIGUSR2 mean nothing to facelightd (docs/daemon.md): ignored, as their default action would end it.
  std::signal(SIGUSR1, SIG_IGN);
  std::signal(SIGUSR2, SIG_IGN);

  std::string boardFile, replayFile, replayPace = "recorded", replayUtc, faceModelFile = defaultFaceModel();
  std::string landmarkFile = face::kDefaultLandmarkModel, socketPath = defaultSocket(), logFile, snapshotDir = "-";
  std::string recordDir;
  double recordMaxSeconds = 900;
  std::uint64_t recordMaxMiB = 4096, recordKeepFreeMiB = 512;
  std::vector<double> siteArgs;
  std::uint64_t stopAfter = 0;
  double inputGamma = -1, replaySpeed = 1.0;
  double lightHold_s = std::chrono::duration<double>(daemon::LightHoldSettings{}.hold).count();
  int detectEvery = 10, userShapeFrames = 0, userFaceFrames = 30;
  // The whole-number options as typed, converted and range-checked after parsing (wholeNumber).
  std::string recordMaxMiBText = std::to_string(recordMaxMiB),
              recordKeepFreeMiBText = std::to_string(recordKeepFreeMiB);
  std::string stopAfterText = "0", detectEveryText = std::to_string(detectEvery);
  std::string userShapeFramesText = std::to_string(userShapeFrames),
              userFaceFramesText = std::to_string(userFaceFrames);
  bool noUserLearning = false;
  CLI::App app{"facelightd: the light of the scene from the user's face, in world directions"};
  app.set_version_flag("--version", std::string("facelightd ") + facelight_version::text());
  app.add_option("--board", boardFile, "board file (board/README.md): live front camera and IMU");
  std::string checkBoardFile;
  app.add_option("--check-board", checkBoardFile,
                 "open every device FILE names (a frame per camera, a second of IMU, each GPIO line, the display), "
                 "print what answered and how to fix the rest, exit 0 / 1 (missing) / 2 (bad file); also under the "
                 "unit's sandbox where systemd runs");
  app.add_option("--replay", replayFile, "a recording (facelight-record): its front stream and IMU, as hardware");
  app.add_option("--replay-pace", replayPace, "recorded (real time, --replay-speed) | fast")->capture_default_str();
  app.add_option("--replay-speed", replaySpeed, "with --replay-pace recorded (0.001 to 1000)")->capture_default_str();
  bool replayLoop = false;
  app.add_flag("--replay-loop", replayLoop,
               "replay the recording again and again, time running on across laps (a soak; stop with SIGTERM)");
  app.add_option("--replay-utc", replayUtc, "UTC of the recording's first frame (ISO 8601), for the sun");
  app.add_option("--face-model", faceModelFile, "FLFM face model")->capture_default_str();
  app.add_option("--landmarks", landmarkFile, "dlib 68-point shape predictor")->capture_default_str();
  app.add_option("--socket", socketPath, "diagnostics socket (facelightctl)")->capture_default_str();
  app.add_option("--site", siteArgs, "LAT,LON[,ELEVATION_M]: fuse with the astronomical sun")->delimiter(',');
  app.add_option("--estimates", stopAfterText, "stop after this many estimates (0: run until stopped)");
  app.add_option("--log-json", logFile, "append one JSON line per estimate");
  app.add_option("--input-gamma", inputGamma, "camera encoding (default: 2.2 live, 1 for a replay)");
  app.add_option("--detect-every", detectEveryText,
                 "full face detection every N frames, tracking between (default: the preset's)")
      ->capture_default_str();
  std::string presetName;
  std::vector<std::string> presetNames;
  for (board::QualityPreset p : board::kQualityPresets) presetNames.emplace_back(board::qualityPresetName(p));
  app.add_option("--preset", presetName,
                 "the quality preset, eco | default | best (docs/daemon.md, \"Quality presets\"); default: the board "
                 "file's [quality] preset, for a replay default; explicit options (--detect-every) win over it")
      ->check(CLI::IsMember(presetNames));
  app.add_option("--snapshot-dir", snapshotDir,
                 "where `facelightctl snapshot` writes front.png (default: the socket's folder; '' turns it off)");
  app.add_option("--record-dir", recordDir,
                 "where `facelightctl record start` and the record button write the session (default: off)");
  app.add_option("--record-max-seconds", recordMaxSeconds,
                 "a recording ends by itself after this much sensor time (s, 1 to 86400)")
      ->capture_default_str();
  app.add_option("--record-max-mib", recordMaxMiBText, "a recording ends by itself at this size (MiB, 1 to 2^20)")
      ->capture_default_str();
  app.add_option("--record-keep-free-mib", recordKeepFreeMiBText,
                 "free space a recording leaves on its disk (MiB): refused below it, its size capped above it")
      ->capture_default_str();
  std::string scenePolicy = "on";
  app.add_option("--scene-policy", scenePolicy,
                 "on: each frame leaves out what its scene does not need (docs/scene-policy.md); off: every frame "
                 "does everything (the reference)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--light-hold", lightHold_s,
                 "seconds the last face light stays on the find after the face was lost (then the overcast sky; 0 "
                 "to 60)")
      ->capture_default_str();
  app.add_flag("--no-user-learning", noUserLearning, "read every frame with the mean face (no user shape or face)");
  bool noSunCalibration = false;
  app.add_flag("--no-sun-calibration", noSunCalibration,
               "with --site: do not calibrate the user's face pitch from the sun (geo::SunPitchCalibration)");
  app.add_option("--user-shape-frames", userShapeFramesText,
                 "learn the user's shape first, from this many frames' median landmarks (0: no shape; measured worse)")
      ->capture_default_str();
  app.add_option("--user-face-frames", userFaceFramesText, "frames of distinct light the user's face is solved from")
      ->capture_default_str();
  BackOptions back;
  app.add_option("--output", back.output,
                 "the back path's frames: kms | surfaceless[:DIR] (PNG per frame) | none (default: kms live, none "
                 "for a replay)");
  app.add_option("--marker-layout", back.markerLayoutFile, "tag layout TOML (pipeline/tracking/tag_pose.hpp)");
  app.add_option("--marker", back.marker, "ID,SIZE_M: a single tag36h11 marker (default 0,0.16)")->delimiter(',');
  app.add_option("--samples", back.samples,
                 "the back path's samples per pixel: 4 draws the find with 4x MSAA (render/gl/README.md: +21 % of "
                 "the back frame's CPU on llvmpipe); 1 none")
      ->capture_default_str();
  app.add_option("--find", back.finds,
                 "the virtual find: a site model name, a .flprt file, or a find.toml (its asset at its placement in "
                 "the marker layout's frame); repeat for several finds at once")
      ->capture_default_str();
  app.add_option("--back-calibration", back.calibrationFile,
                 "back-camera intrinsics (OpenCV YAML; live default: the board's)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help: 0; any refusal: the usage status
  }
  if (!checkBoardFile.empty()) return daemon::runCheckBoard(checkBoardFile, true);
  // Every number of the command line, finite and in its range, before anything starts: exit 2 naming the option.
  constexpr std::uint64_t kMaxInt = std::numeric_limits<int>::max();
  for (const auto& problem : {
           wholeNumber("--estimates", stopAfterText, 0, std::numeric_limits<std::uint64_t>::max(), "", stopAfter),
           wholeNumber("--detect-every", detectEveryText, 1, kMaxInt, " frames", detectEvery),
           wholeNumber("--user-shape-frames", userShapeFramesText, 0, kMaxInt, " frames", userShapeFrames),
           wholeNumber("--user-face-frames", userFaceFramesText, 3, kMaxInt, " frames", userFaceFrames),
           wholeNumber("--record-max-mib", recordMaxMiBText, 1, std::uint64_t{1} << 20, " MiB", recordMaxMiB),
           // in bytes (<< 20) it must fit in 64 bits: a bigger one wrapped and turned the free-space guard off
           wholeNumber("--record-keep-free-mib", recordKeepFreeMiBText, 0,
                       std::numeric_limits<std::uint64_t>::max() >> 20, " MiB", recordKeepFreeMiB),
           outOfRange("--record-max-seconds", recordMaxSeconds, 1, 86400, " s"),
           outOfRange("--light-hold", lightHold_s, 0, 60, " s"),
           outOfRange("--replay-speed", replaySpeed, 1e-3, 1e3, ""),
           app.count("--input-gamma") ? outOfRange("--input-gamma", inputGamma, 0.5, 4, "") : std::nullopt,
           app.count("--marker") ? markerProblem(back.marker) : std::nullopt,
       })
    if (problem) return usage(*problem);
  if (!siteArgs.empty())
    if (auto site = parseSite(siteArgs); !site) return usage(site.error().message);
  if (back.output.empty()) back.output = boardFile.empty() ? "none" : "kms";
  if (boardFile.empty() == replayFile.empty()) return fail("give exactly one of --board (live) or --replay FILE");
  if (replayPace != "recorded" && replayPace != "fast") return fail("--replay-pace: recorded or fast");

  daemon::DaemonSettings settings;
  daemon::FrontPathSettings front;
  front.clock = [] {  // the estimation thread's CPU time: each frame's stages in the log and the status
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  // The quality preset: --preset, else the board file's, else (a replay) default; applied below, once it is known.
  std::optional<board::QualityPreset> preset;
  std::string presetFrom = "--preset";
  if (app.count("--preset")) preset = board::parseQualityPreset(presetName);
  front.user.enabled = !noUserLearning;
  front.calibrateWithSun = !noSunCalibration;
  front.user.learnShape = userShapeFrames > 0;
  front.user.shapeFrames = std::max(1, userShapeFrames);
  front.user.faceFrames = userFaceFrames;
  daemon::DaemonSources sources;
  daemon::LiveHardware hardware;
  PanelHardware panelHardware;
  std::string origin;
  nlohmann::json recordingMeta = nlohmann::json::object();  // each recording's first record: what made it
  if (!boardFile.empty()) {
    const auto text = readText(boardFile);
    if (!text) return fail("board file '" + boardFile + "': cannot open");
    auto board = board::parseBoardConfig(*text, boardFile);
    if (!board) return fail(board.error().message);
    front.T_device_front = board->front.T_device_camera;
    front.T_device_back = board->back.T_device_camera;
    front.inputGamma = inputGamma > 0 ? inputGamma : 2.2;
    auto photometry = daemon::cameraPhotometryFromKeys(board->front.response, board->front.fNumber,
                                                       board->front.calibration_cds_m2, "board " + board->name);
    if (!photometry) return fail(boardFile + ": cameras.front: " + photometry.error().message);
    front.photometry = std::move(*photometry);
    front.photometry.colour = board->front.colour;
    auto cam = daemon::openCamera(*board, daemon::CameraSide::Front);
    if (!cam) return fail(cam.error().message);
    sources.front = std::move(*cam);
    if (back.output != "none") {
      auto b = daemon::openCamera(*board, daemon::CameraSide::Back);
      if (!b) return fail(b.error().message);
      sources.back = std::move(*b);
      if (back.calibrationFile.empty())
        back.calibrationFile = (std::filesystem::path(boardFile).parent_path() / board->back.calibration).string();
      back.kmsConnector = board->display.connector;
      back.width = board->back.width;
      auto bp = daemon::cameraPhotometryFromKeys(board->back.response, board->back.fNumber,
                                                 board->back.calibration_cds_m2, "board " + board->name, "back");
      if (!bp) return fail(boardFile + ": cameras.back: " + bp.error().message);
      back.photometry = std::move(*bp);
      if (!board->back.controls.autoWhiteBalance && board->back.controls.colourGains)
        back.colourGains = board->back.controls.colourGains;
      back.height = board->back.height;
    }
    // Without its IMU the unit still reads the light (in the front camera's frame): a NACKing or missing chip is
    // reported in the status, not a reason to stop.
    auto imu = daemon::openImu(*board, hardware);
    if (imu)
      sources.imu = std::move(*imu);
    else {
      settings.imuUnavailable = imu.error().message;
      std::fprintf(stderr, "facelightd: running without the IMU: %s\n", imu.error().message.c_str());
    }
    settings.clock = daemon::WallClock::system();
    settings.deliveredAt = [](Timestamp s) -> std::optional<Timestamp> { return s; };  // live: V4L2's monotonic stamps
    openPanel(*board, panelHardware);
    if (!preset) {
      preset = board->quality.preset;
      presetFrom = "the board's [quality]";
    }
    origin = "board " + board->name;
    recordingMeta["board_file"] = boardFile;
    recordingMeta["board_toml"] = *text;  // the mounts and calibrations a replay of it needs
  } else {
    auto reader = drivers::recording::RecordingReader::open(replayFile);
    if (!reader) return fail(reader.error().message);
    if ((*reader)->truncation()) std::fprintf(stderr, "facelightd: %s\n", (*reader)->truncation()->c_str());
    for (const auto& p : (*reader)->problems()) std::fprintf(stderr, "facelightd: skipped: %s\n", p.message.c_str());
    const auto pace = replayPace == "fast" ? drivers::recording::ReplayPace::AsFastAsPossible
                                           : drivers::recording::ReplayPace::Recorded;
    drivers::recording::ReplayOptions ro;
    ro.stream = "front";
    ro.pace = pace;
    ro.speed = replaySpeed;
    ro.epoch = std::make_shared<drivers::recording::ReplayEpoch>();  // frames and IMU keep their recorded timing
    if (replayLoop) {  // every stream shifted by the same lap, so they stay in step
      ro.loop = true;
      ro.lapShift = drivers::recording::lapPeriod(**reader);
      if (ro.lapShift.count() <= 0) return fail("--replay-loop: " + replayFile + " holds no stamped records");
    }
    auto src = drivers::recording::ReplayFrameSource::create(*reader, ro);
    if (!src) return fail(src.error().message);
    // What the recording says of itself (its first metadata record; docs/recording-format.md) fills in what the
    // command line leaves out: the board's mounts, the site and the first frame's UTC, the cameras' encoding and
    // calibration, the face model and the marker (a simulated session carries all of them: docs/field-session.md).
    const auto meta = recordingMetadata(**reader, replayFile);
    if (!meta) return fail(meta.error().message);
    if (meta->board) {
      front.T_device_front = meta->board->front.T_device_camera;
      front.T_device_back = meta->board->back.T_device_camera;
      std::fprintf(stderr, "facelightd: the recording's board (%s): its camera mounts\n", meta->board->name.c_str());
    }
    if (siteArgs.empty() && meta->site) {
      siteArgs = {meta->site->latitude_deg, meta->site->longitude_deg, meta->site->elevation_m};
      std::fprintf(stderr, "facelightd: the recording's site %.5f,%.5f,%.0f\n", siteArgs[0], siteArgs[1], siteArgs[2]);
    }
    if (inputGamma <= 0 && meta->frontGamma) inputGamma = *meta->frontGamma;
    if (meta->frontPhotometry) {
      front.photometry = *meta->frontPhotometry;
    } else if (meta->board) {
      auto p = daemon::cameraPhotometryFromKeys(meta->board->front.response, meta->board->front.fNumber,
                                                meta->board->front.calibration_cds_m2, "the recording's board");
      if (p) {
        front.photometry = std::move(*p);
        front.photometry.colour = meta->board->front.colour;
      }
    } else {
      front.photometry.unknownWhy = "the recording names no front camera response";
    }
    if (back.calibrationFile.empty() && !meta->backCalibration.empty()) back.calibrationFile = meta->backCalibration;
    if (meta->backPhotometry) {
      back.photometry = *meta->backPhotometry;
    } else if (meta->board) {
      auto p = daemon::cameraPhotometryFromKeys(meta->board->back.response, meta->board->back.fNumber,
                                                meta->board->back.calibration_cds_m2, "the recording's board", "back");
      if (p) back.photometry = std::move(*p);
    } else {
      back.photometry.unknownWhy = "the recording names no back camera response";
    }
    if (!app.count("--find") && !meta->finds.empty()) {
      back.finds = meta->finds;
      std::fprintf(stderr, "facelightd: the recording's finds: %zu\n", meta->finds.size());
    }
    if (!app.count("--face-model") && !meta->faceModel.empty()) {
      faceModelFile = meta->faceModel;
      std::fprintf(stderr, "facelightd: the recording's face model %s\n", faceModelFile.c_str());
    }
    if (!app.count("--marker") && back.markerLayoutFile.empty() && meta->marker) back.marker = *meta->marker;
    if (replayUtc.empty() && meta->startUtc && meta->startStamp) {
      auto unix = daemon::unixFromCivil(*meta->startUtc);
      if (!unix) return fail(replayFile + ": metadata started.utc: " + unix.error().message);
      settings.clock = daemon::WallClock(*meta->startStamp, *unix);
      std::fprintf(stderr, "facelightd: the recording's clock: %s at its first frame\n",
                   geo::formatIso8601(*meta->startUtc).c_str());
    }
    if (!replayUtc.empty()) {
      auto utc = geo::parseIso8601(replayUtc);
      if (!utc) return fail("--replay-utc: " + utc.error().message);
      auto unix = daemon::unixFromCivil(*utc);
      if (!unix) return fail("--replay-utc: " + unix.error().message);
      if ((*src)->frameCount() > 0) settings.clock = daemon::WallClock((*src)->frameStamp(0), *unix);
    }
    sources.front = std::move(*src);
    if (back.output != "none") {
      drivers::recording::ReplayOptions bo = ro;
      bo.stream = "back";
      auto b = drivers::recording::ReplayFrameSource::create(*reader, bo);
      if (!b) return fail("--output needs the recording's back stream: " + b.error().message);
      back.width = static_cast<int>((*b)->format().width);
      back.height = static_cast<int>((*b)->format().height);
      sources.back = std::move(*b);
    }
    auto imu = std::make_unique<drivers::recording::ImuReplaySource>(*reader, pace, replaySpeed, ro.epoch);
    if (replayLoop) imu->loopWithShift(ro.lapShift);
    sources.imu = std::move(imu);
    front.inputGamma = inputGamma > 0 ? inputGamma : 1.0;
    settings.losslessFrames = pace == drivers::recording::ReplayPace::AsFastAsPossible;
    if (pace == drivers::recording::ReplayPace::Recorded)  // a back frame's latency: from when it was due
      settings.deliveredAt = [epoch = ro.epoch, replaySpeed](Timestamp s) -> std::optional<Timestamp> {
        const auto o = epoch->origin();
        if (!o) return std::nullopt;
        return o->second +
               Duration(static_cast<std::int64_t>(static_cast<double>((s - o->first).count()) / replaySpeed));
      };
    origin = "replay " + replayFile;
    recordingMeta["replayed_from"] = replayFile;
  }
  if (!preset) presetFrom = "no --preset: a replay's default";
  const board::QualityPreset quality = preset.value_or(board::QualityPreset::Default);
  const daemon::PresetKnobs knobs = daemon::presetKnobs(quality);
  settings.preset = board::qualityPresetName(quality);
  std::fprintf(stderr, "facelightd: quality preset %s (%s)\n", settings.preset.c_str(), presetFrom.c_str());
  // An explicit --detect-every N wins over the preset's cadences: N, and the daemon's own rule for the scene policy's
  // held-still and fast cadences (max(N, 30), min(N, 5)), as without presets.
  const bool explicitCadence = app.count("--detect-every") > 0;
  const scene::ScenePolicySettings cadence;
  if (!explicitCadence) detectEvery = knobs.detectEvery;
  front.tracker.detectEvery = detectEvery;
  front.scenePolicy.enabled = scenePolicy == "on";
  front.scenePolicy.detectEvery = detectEvery;
  front.scenePolicy.detectEveryStill =
      std::max(detectEvery, explicitCadence ? cadence.detectEveryStill : knobs.detectEveryStill);
  front.scenePolicy.detectEveryFast =
      std::min(detectEvery, explicitCadence ? cadence.detectEveryFast : knobs.detectEveryFast);
  front.scenePolicy.relightAbove_deg = knobs.relightAbove_deg;
  front.preprocess.resize = knobs.detectScale;
  back.knobs = knobs;
  if (!siteArgs.empty()) {
    auto site = parseSite(siteArgs);
    if (!site) return fail(site.error().message);
    settings.site = *site;
    if (!settings.clock) std::fprintf(stderr, "facelightd: --site without a clock (--replay-utc): sun not fused\n");
  }
  settings.stopAfterEstimates = stopAfter;
  settings.snapshotDir =
      snapshotDir == "-" ? std::filesystem::path(socketPath).parent_path() : std::filesystem::path(snapshotDir);
  settings.lightHold.hold = std::chrono::duration_cast<Duration>(std::chrono::duration<double>(lightHold_s));
  settings.recorder.dir = recordDir;
  settings.recorder.limits.maxBytes = recordMaxMiB << 20;
  settings.recorder.keepFreeBytes = recordKeepFreeMiB << 20;
  settings.recorder.limits.maxDuration =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(recordMaxSeconds));
  recordingMeta["origin"] = origin;
  settings.recordingMetadata = std::move(recordingMeta);

  if (sources.back) {
    auto factory = backStageFactory(back, back.width, back.height, front);
    if (!factory) return fail(factory.error().message);
    sources.makeBackStage = std::move(*factory);
  }
  auto model = daemon::loadFaceModelFile(faceModelFile);
  if (!model) return fail(model.error().message);
  auto landmarks = face::DlibLandmarkModel::load(landmarkFile);
  if (!landmarks) return fail("landmark model '" + landmarkFile + "': " + landmarks.error().message);
  auto path = daemon::FrontPath::create(*landmarks, std::move(*model), front);
  if (!path) return fail(path.error().message);

  std::unique_ptr<JsonLog> log;
  if (!logFile.empty()) {
    log = std::make_unique<JsonLog>(logFile, settings.preset);
    if (auto e = log->openError()) return fail("--log-json '" + logFile + "': cannot write: " + *e);
    settings.backLog = [&log](const nlohmann::json& j) { log->write(j); };
  }
  daemon::Daemon d(
      std::move(sources), std::move(*path), settings,
      log ? daemon::Daemon::Sink([&log](const daemon::FrontResult& r) { log->write(r); }) : daemon::Daemon::Sink{});
  auto server =
      daemon::DiagnosticsServer::open(socketPath, [&d](std::string_view req) { return d.handleRequest(req); });
  if (!server) return fail(server.error().message);
  if (Status s = d.start(); !s) return fail(s.error().message);
  std::thread diagnostics([&server] { (*server)->serve(); });
  // The buttons and the LED, on their own thread (the LED's patterns need ~50 ms steps).
  std::atomic<bool> panelStop{false};
  std::thread panelThread;
  if (panelHardware.buttons || panelHardware.led) {
    panelThread = std::thread([&] {
      daemon::Panel panel(panelHardware.buttons.get(), panelHardware.led.get(), panelHardware.clock);
      ButtonJob pictures, recording;  // declared before the actions that use them, so they outlive them
      const daemon::PanelActions actions{
          [&d] { d.forgetUser(); },
          [&d, &pictures] {
            std::fprintf(stderr, "facelightd: snapshot: %s\n", d.statusJson().c_str());
            pictures.run("snapshot", [&d] { return d.handleRequest("snapshot"); });
          },
          [](const std::string& line) { std::fprintf(stderr, "facelightd: %s\n", line.c_str()); },
          [&d, &recording] { recording.run("record", [&d] { return d.toggleRecording(); }); },
          [&d](const GpioEvent& e) { d.noteGpio(e); }};
      while (!panelStop) panel.step(std::chrono::milliseconds(50), d.panelState(drivers::monotonicNow()), actions);
    });
  }
  std::fprintf(stderr, "facelightd: %s; diagnostics at %s\n", origin.c_str(), socketPath.c_str());

  daemon::SystemdNotifier notify;
  const Duration tick =
      notify.watchdogPeriod() ? *notify.watchdogPeriod() / 4 : Duration(std::chrono::milliseconds(500));
  bool ready = false, wasHealthy = false;
  Timestamp lastStatus{};
  int rc = 0;
  std::string why = "finished";
  while (!d.finished()) {
    pollfd p{sigfd.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(tick).count()));
    if (r > 0) {
      signalfd_siginfo si{};
      if (::read(sigfd.get(), &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
        if (si.ssi_signo == SIGHUP) {
          std::fprintf(stderr, "facelightd: SIGHUP: %s\n", d.health(drivers::monotonicNow()).status.c_str());
          continue;
        }
        why = si.ssi_signo == SIGTERM ? "SIGTERM" : "SIGINT";
        break;
      }
    }
    if (auto fatal = d.fatal()) {
      why = *fatal;
      (void)notify.trigger(*fatal);
      rc = 1;
      break;
    }
    const Timestamp now = drivers::monotonicNow();
    const daemon::HealthVerdict h = d.health(now);
    if (!ready && d.ready()) {
      (void)notify.ready(h.status);
      ready = true;
      lastStatus = now;
    } else if (h.healthy != wasHealthy || now - lastStatus >= std::chrono::seconds(5)) {
      (void)notify.status(h.status);  // on a change of health, else every 5 s: STATUS is for people
      lastStatus = now;
    }
    wasHealthy = h.healthy;
    if (h.healthy) (void)notify.watchdog();
  }
  if (auto fatal = d.fatal(); fatal && rc == 0) {  // the camera failed as the frames ran out: still a failure
    why = *fatal;
    (void)notify.trigger(*fatal);
    rc = 1;
  }
  (void)notify.stopping();
  d.requestStop();
  d.join();
  panelStop = true;
  if (panelThread.joinable()) panelThread.join();
  (*server)->stop();
  diagnostics.join();
  if (auto rec = d.recording())
    std::fprintf(stderr, "facelightd: recording %s: %s, %llu records, %llu bytes%s%s\n", rec->file.c_str(),
                 rec->state.c_str(), static_cast<unsigned long long>(rec->records),
                 static_cast<unsigned long long>(rec->bytes), rec->message.empty() ? "" : ": ", rec->message.c_str());
  if (log) {  // every writer has stopped: a lost line is a failed run (exit 3) unless it failed otherwise
    const auto [lines, lost] = log->linesAndLost();
    if (lost > 0) {
      std::fprintf(stderr, "facelightd: --log-json '%s': %llu of %llu lines lost\n", log->path().c_str(),
                   static_cast<unsigned long long>(lost), static_cast<unsigned long long>(lines));
      if (rc == 0) rc = 3;
    }
  }
  std::fprintf(stderr, "facelightd: stopping (%s) after %llu estimates\n", why.c_str(),
               static_cast<unsigned long long>(d.estimates()));
  return rc;
}
