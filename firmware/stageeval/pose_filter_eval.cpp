// facelight-stageeval pose-filter: the back camera's marker pose filter (pipeline/tracking PoseFilter, a
// constant-velocity error-state Kalman filter on SE(3)) against the truth of a synthetic hand-held trajectory, over
// its settings (PoseFilterSettings), with "no filter" (the raw solve, MarkerTrackerSettings::smoothing = false) as
// a row.
//
// Truth: a person at chest height holds the unit over a marker on the ground ~1.6 m ahead: slow sway (position
// 8-15 mm, rotation 0.8-1.5 deg at 0.2-0.4 Hz), a 9 Hz tremor (0.2 mm, 0.05 deg), and fast turns, yaw excursions
// of 20-30 deg out and back, each leg a minimum-jerk profile s(u) = 10u^3 - 15u^4 + 6u^5 over 0.6 s (Flash &
// Hogan 1985; peak rate 1.875 A / T, ~90 deg/s; peak angular acceleration 5.77 A / T^2). Measurements at 30 Hz:
// the rotation perturbed on the left about the camera axes, Exp(d_theta) R, d_theta ~ N(0, (0.5 deg)^2 I), the
// translation by N(0, diag(2, 2, 5 mm)^2) (depth is the worst-measured axis of a marker solve), each with that
// covariance, as PoseEstimate::covariance is defined; 3 % of frames dropped at random plus a short (0.3 s, under
// maxGap) and a long (1 s, over it) loss of the marker; 1 % outliers (a 10-40 deg rotation about an axis in the
// image plane, the planar ambiguity's kind, and 30 mm of translation) that carry the ordinary covariance.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

#include "facelight/tracking/pose_filter.hpp"
#include "stageeval.hpp"

namespace facelight::stageeval {
namespace {

namespace tr = facelight::tracking;

constexpr double kRate_Hz = 30;
constexpr double kRotSigma_deg = 0.5;
const Vec3 kPosSigma_m(0.002, 0.002, 0.005);
constexpr double kDropProbability = 0.03;
constexpr double kOutlierProbability = 0.01;
constexpr double kTurnLeg_s = 0.6, kTurnHold_s = 1.2, kTurnRecovery_s = 0.5;
constexpr std::uint64_t kSeed = 30;
constexpr double kGateOff = 1e12;  // a chi^2 gate no innovation reaches

struct Scenario {
  double duration_s;
  int passes;  // timed passes over the measurements (errors from the first; every pass is identical)
  std::vector<std::pair<double, double>> turns;  // start (s), yaw amplitude (deg)
  std::vector<std::pair<double, double>> gaps;   // marker lost: start (s), length (s)
};

Scenario scenarioFor(Size s) {
  if (s == Size::Smoke) return {12, 1, {{3, 25}, {8, -30}}, {{2.0, 0.3}, {6.5, 1.0}}};
  Scenario report{120, 5, {}, {{14.0, 0.3}, {36.0, 1.0}, {74.0, 0.3}, {96.0, 1.0}}};
  const double amplitudes[] = {25, -30, 20, -25, 30};
  for (int i = 0; i < 10; ++i) report.turns.emplace_back(5 + 12 * i, amplitudes[i % 5]);
  return report;
}

/// Minimum-jerk position on [0, 1].
double minJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}

class HandHeld {
 public:
  explicit HandHeld(const Scenario& s) : turns_(s.turns) {
    // The unit at 1.3 m, 1 m back from the marker (world z up, marker at the origin), looking at it: OpenCV camera
    // axes x right, y down, z forward.
    p0_ = Vec3(0, -1.0, 1.3);
    const Vec3 z = (-p0_).normalized(), x = z.cross(Vec3::UnitZ()).normalized(), y = z.cross(x);
    r0_.col(0) = x;
    r0_.col(1) = y;
    r0_.col(2) = z;
  }

  /// The marker's (layout's) pose in the camera at time t: T_cam_layout = T_world_cam^-1 (T_world_layout = I).
  [[nodiscard]] Iso3 T_cam_layout(double t) const {
    constexpr double w = 2 * kPi;
    const double yaw = degToRad(1.5 * std::sin(w * 0.2 * t)) + turnYaw(t);
    const Vec3 camAngles = degToRad(1.0) * Vec3(1.2 * std::sin(w * 0.27 * t + 0.5) + 0.05 * std::sin(w * 9 * t),
                                                0.05 * std::sin(w * 9 * t + 1), 0.8 * std::sin(w * 0.31 * t + 1.3));
    const Vec3 sway =
        Vec3(0.015 * std::sin(w * 0.25 * t), 0.010 * std::sin(w * 0.18 * t + 1), 0.008 * std::sin(w * 0.4 * t + 2)) +
        Vec3::Constant(0.0002 * std::sin(w * 9 * t + 2));
    Iso3 T_world_cam = Iso3::Identity();
    T_world_cam.linear() = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() * r0_ * tr::expSo3(camAngles);
    T_world_cam.translation() = p0_ + sway;
    return T_world_cam.inverse();
  }

  /// In a fast turn, or within kTurnRecovery_s of its end.
  [[nodiscard]] bool turning(double t) const {
    for (const auto& [start, amp] : turns_)
      if (t >= start && t < start + 2 * kTurnLeg_s + kTurnHold_s + kTurnRecovery_s) return true;
    return false;
  }

 private:
  [[nodiscard]] double turnYaw(double t) const {
    double yaw = 0;
    for (const auto& [start, amp] : turns_) {
      const double u = t - start, back = u - kTurnLeg_s - kTurnHold_s;
      if (u > 0) yaw += degToRad(amp) * (minJerk(u / kTurnLeg_s) - minJerk(back / kTurnLeg_s));
    }
    return yaw;
  }

  std::vector<std::pair<double, double>> turns_;
  Vec3 p0_;
  Mat3 r0_;
};

struct Measurement {
  tr::PoseEstimate estimate;
  Iso3 truth;
  bool turning = false;
  bool outlier = false;
};

struct MeasurementSet {
  std::vector<Measurement> frames;  // the frames with a measurement
  int total = 0, dropped = 0, outliers = 0;
};

/// The 30 Hz measurements of the trajectory (fixed seed).
MeasurementSet measure(const HandHeld& truth, const Scenario& sc) {
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, 1);
  tr::Mat6 cov = tr::Mat6::Zero();
  cov.topLeftCorner<3, 3>() = std::pow(degToRad(kRotSigma_deg), 2) * Mat3::Identity();
  cov.bottomRightCorner<3, 3>() = kPosSigma_m.cwiseAbs2().asDiagonal();
  MeasurementSet set;
  set.total = static_cast<int>(sc.duration_s * kRate_Hz);
  for (int k = 0; k < set.total; ++k) {
    const double t = k / kRate_Hz;
    const bool randomDrop = u(rng) < kDropProbability, outlier = u(rng) < kOutlierProbability;
    Vec3 dTheta(n(rng), n(rng), n(rng)), dP(n(rng), n(rng), n(rng));
    dTheta *= degToRad(kRotSigma_deg);
    dP = dP.cwiseProduct(kPosSigma_m);
    if (outlier) {  // an axis in the image plane, 10-40 deg; 30 mm per axis
      const double axis = 2 * kPi * u(rng);
      dTheta = degToRad(10 + 30 * u(rng)) * Vec3(std::cos(axis), std::sin(axis), 0);
      dP = 0.03 * Vec3(n(rng), n(rng), n(rng));
    }
    bool lost = randomDrop;
    for (const auto& [start, len] : sc.gaps) lost = lost || (t >= start && t < start + len);
    if (lost) {
      ++set.dropped;
      continue;
    }
    Measurement m;
    m.truth = truth.T_cam_layout(t);
    m.turning = truth.turning(t);
    m.outlier = outlier;
    set.outliers += outlier ? 1 : 0;
    m.estimate.stamp = Timestamp{std::chrono::nanoseconds(std::llround(t * 1e9))};
    m.estimate.T_cam_layout = Iso3::Identity();
    m.estimate.T_cam_layout.linear() = tr::expSo3(dTheta) * m.truth.linear();
    m.estimate.T_cam_layout.translation() = m.truth.translation() + dP;
    m.estimate.covariance = cov;
    set.frames.push_back(m);
  }
  return set;
}

// ---- the sweep ----

struct FilterSetting {
  bool filtered = true;
  tr::PoseFilterSettings settings;
  [[nodiscard]] std::string label() const {
    if (!filtered) return "no filter (raw)";
    const auto& s = settings;
    const std::string gate = s.gateChi2 >= kGateOff ? "off" : num(s.gateChi2);
    return "q_rot=" + num(s.angularAccelNoise) + " q_lin=" + num(s.linearAccelNoise) + " gate=" + gate +
           " reset=" + std::to_string(s.resetAfterRejects) +
           " gap=" + std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(s.maxGap).count()) + "ms";
  }
  /// The daemon's marker tracker: MarkerTrackerSettings{} (smoothing on, PoseFilterSettings{}).
  [[nodiscard]] bool isDefault() const {
    const tr::PoseFilterSettings d;
    const auto& s = settings;
    return filtered && s.angularAccelNoise == d.angularAccelNoise && s.linearAccelNoise == d.linearAccelNoise &&
           s.gateChi2 == d.gateChi2 && s.resetAfterRejects == d.resetAfterRejects && s.maxGap == d.maxGap;
  }
};

std::vector<FilterSetting> sweep() {
  std::vector<FilterSetting> out{{false, {}}};
  auto with = [&](auto change) {
    FilterSetting f;
    change(f.settings);
    out.push_back(f);
  };
  // Process noise, q (rad/s^2)^2/Hz and (m/s^2)^2/Hz of the white-noise acceleration (Bar-Shalom et al. §6.2.2).
  for (double qr : {0.05, 0.5, 5.0, 50.0})
    for (double qt : {0.005, 0.05, 0.5, 5.0})
      with([&](tr::PoseFilterSettings& s) {
        s.angularAccelNoise = qr;
        s.linearAccelNoise = qt;
      });
  // The gate, chi^2 with 6 dof at 0.95, 0.99, 0.9999, and never.
  for (double g : {12.59, 16.81, 27.86, kGateOff}) with([&](tr::PoseFilterSettings& s) { s.gateChi2 = g; });
  for (int r : {1, 2, 6}) with([&](tr::PoseFilterSettings& s) { s.resetAfterRejects = r; });
  for (int ms : {200, 1500}) with([&](tr::PoseFilterSettings& s) { s.maxGap = std::chrono::milliseconds(ms); });
  return out;
}

struct RunStats {
  std::vector<double> pos_mm, rot_deg, posTurn_mm, rotTurn_deg, posSteady_mm, rotSteady_deg;
  int gated = 0, resets = 0;
  double usPerUpdate = 0;
  void add(const Iso3& est, const Measurement& m) {
    const double p = 1e3 * (est.translation() - m.truth.translation()).norm();
    const double r = radToDeg(tr::rotationDistance(est, m.truth));
    pos_mm.push_back(p);
    rot_deg.push_back(r);
    (m.turning ? posTurn_mm : posSteady_mm).push_back(p);
    (m.turning ? rotTurn_deg : rotSteady_deg).push_back(r);
  }
};

/// One setting over the measurements: errors at every measured frame (the filter's output there), and the update's
/// thread CPU time, the median over every update of every pass.
Result<RunStats> run(const FilterSetting& fs, const MeasurementSet& set, int passes) {
  RunStats st;
  if (!fs.filtered) {
    for (const Measurement& m : set.frames) st.add(m.estimate.T_cam_layout, m);
    return st;
  }
  std::vector<double> ns;
  ns.reserve(set.frames.size() * static_cast<std::size_t>(passes));
  for (int pass = 0; pass < passes; ++pass) {
    Result<tr::PoseFilter> filter = tr::PoseFilter::create(fs.settings);
    if (!filter) return filter.error();
    for (const Measurement& m : set.frames) {
      const double t0 = threadCpuNs();
      Result<tr::FilteredPose> f = filter->update(m.estimate);
      ns.push_back(threadCpuNs() - t0);
      if (!f) return f.error();
      if (pass > 0) continue;
      st.add(f->T_cam_layout, m);
      st.gated += f->fused ? 0 : 1;
      st.resets += f->reset ? 1 : 0;
    }
  }
  st.usPerUpdate = 1e-3 * median(ns);
  return st;
}

Row rowFor(const FilterSetting& fs, const RunStats& st) {
  Row row;
  row.setting = fs.label();
  row.isDefault = fs.isDefault();
  row.error = rms(st.rot_deg);
  row.errorUnit = "deg_rms";
  row.cpuMs = 1e-3 * st.usPerUpdate;
  const auto& s = fs.settings;
  row.extra = {
      {"position_rms_mm", num(rms(st.pos_mm))},
      {"rotation_p95_deg", num(quantile(st.rot_deg, 0.95))},
      {"position_p95_mm", num(quantile(st.pos_mm, 0.95))},
      {"rotation_rms_steady_deg", num(rms(st.rotSteady_deg))},
      {"rotation_rms_turns_deg", num(rms(st.rotTurn_deg))},
      {"position_rms_steady_mm", num(rms(st.posSteady_mm))},
      {"position_rms_turns_mm", num(rms(st.posTurn_mm))},
      {"gated", std::to_string(st.gated)},
      {"resets", std::to_string(st.resets)},
      {"us_per_update", num(st.usPerUpdate)},
      {"q_rot", fs.filtered ? num(s.angularAccelNoise) : ""},
      {"q_lin", fs.filtered ? num(s.linearAccelNoise) : ""},
      {"gate_chi2", fs.filtered ? num(s.gateChi2) : ""},
      {"reset_after", fs.filtered ? std::to_string(s.resetAfterRejects) : ""},
      {"max_gap_ms",
       fs.filtered ? std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(s.maxGap).count()) : ""}};
  return row;
}

std::vector<std::string> notesFor(const Scenario& sc, const MeasurementSet& set) {
  std::string turns;
  for (const auto& [start, amp] : sc.turns)
    turns += (turns.empty() ? "" : ", ") + num(amp) + " deg at " + num(start) + " s";
  std::string gaps;
  for (const auto& [start, len] : sc.gaps) gaps += (gaps.empty() ? "" : ", ") + num(len) + " s at " + num(start) + " s";
  return {
      "Input: a synthetic hand-held trajectory of " + num(sc.duration_s) + " s (" + std::to_string(set.total) +
          " frames at 30 Hz; " + std::to_string(set.frames.size()) + " with a measurement, " +
          std::to_string(set.dropped) + " dropped, " + std::to_string(set.outliers) + " outliers), fixed seed " +
          std::to_string(kSeed) +
          ": the unit 1.6 m from a ground marker, slow sway (8-15 mm, 0.8-1.5 deg at 0.2-0.4 Hz) and a 9 Hz tremor, "
          "fast yaw turns (" +
          turns + "; minimum-jerk legs of 0.6 s out, 1.2 s held, 0.6 s back, ~90 deg/s peak); the marker lost for " +
          gaps + " besides the 3 % random drops.",
      "Measurement noise: rotation N(0, (0.5 deg)^2) per camera axis (left perturbation), translation N(0, "
      "diag(2, 2, 5) mm^2), given to the filter as the measurement's covariance; 1 % outliers (10-40 deg about an "
      "image-plane axis, 30 mm) with the same covariance.",
      "Error: at every measured frame, the filter's output there (the prediction where the gate refused the "
      "measurement) against the truth; `error` is the rotation RMS (deg), `position_rms_mm` the position's; "
      "`*_turns_*` over the turns and the 0.5 s after each, `*_steady_*` the rest; `gated` and `resets` count "
      "the filter's refusals and restarts (the first frame's and those after a gap over maxGap included).",
      "Default: the daemon's marker tracker (facelightd back path, MarkerTrackerSettings{}: smoothing on, "
      "PoseFilterSettings{}). `no filter (raw)` is the solve itself (smoothing off), which costs nothing here.",
      "Time: thread CPU time (CLOCK_THREAD_CPUTIME_ID) of one PoseFilter::update, median over every update of " +
          std::to_string(sc.passes) +
          " pass(es) (`cpu_ms`, and `us_per_update` in µs; the two clock reads, ~0.05 µs, are included).",
  };
}

}  // namespace

Result<Table> evaluatePoseFilter(Size size) {
  const Scenario sc = scenarioFor(size);
  const HandHeld truth(sc);
  const MeasurementSet set = measure(truth, sc);
  std::fprintf(stderr, "pose-filter: %zu measurements over %.0f s (%d dropped, %d outliers)\n", set.frames.size(),
               sc.duration_s, set.dropped, set.outliers);
  Table table;
  table.title = "Marker pose filter (constant-velocity error-state Kalman filter on SE(3)): error against run time";
  table.notes = notesFor(sc, set);
  const std::vector<FilterSetting> settings = sweep();
  for (std::size_t i = 0; i < settings.size(); ++i) {
    Result<RunStats> st = run(settings[i], set, sc.passes);
    if (!st) return makeError(settings[i].label() + ": " + st.error().message);
    table.rows.push_back(rowFor(settings[i], *st));
    const Row& r = table.rows.back();
    std::fprintf(stderr, "pose-filter: [%zu/%zu] %s: rotation RMS %.3g deg, position RMS %s mm, %.2f us/update\n",
                 i + 1, settings.size(), r.setting.c_str(), r.error, r.extra[0].second.c_str(), st->usPerUpdate);
  }
  return table;
}

}  // namespace facelight::stageeval
