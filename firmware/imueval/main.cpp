// facelight-imueval: orientation error against run time on the field-walk trajectory (known ground truth).
//
// For every sample rate × filter gain × variant it runs the AHRS over the 120 s scenario (slow pans, fast turns,
// a walk, a magnet waved past, pitch through −90°) and reports tilt and heading error (RMS, p95, max; overall and
// per segment, after a 10 s settling time) and the filter's cost per update. Variants:
//   full       rejection of non-gravity acceleration and magnetic disturbance, bias estimation (the default)
//   no-reject  the cheap path: no rejection tests (what a static, magnet-free scene needs)
//   imu-only   no magnetometer (heading is unobservable and drifts with the gyro bias)
// --through-driver feeds the filter from the ICM-20948 driver reading the register-level simulator over the
// simulated bus (quantisation, sample-and-hold, poll latency in the stamps), instead of ideal samples.
// Writes <out>/imueval.md, imueval_summary.csv, imueval_timeseries.csv, imueval_error_vs_time.png and
// imueval_error_vs_cost.png.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "facelight/drivers/icm20948.hpp"
#include "facelight/drivers/imu_sim.hpp"
#include "facelight/drivers/sim_i2c_bus.hpp"
#include "facelight/motion/ahrs.hpp"
#include "facelight/motion/synthetic.hpp"

namespace fl = facelight;
namespace fm = facelight::motion;
namespace fd = facelight::drivers;

namespace {

struct Config {
  double rate_Hz;
  double gain;
  std::string variant;
};

struct Stats {
  std::vector<double> tilt, heading;  // degrees, |error|
  void add(double t, double h) {
    tilt.push_back(t);
    heading.push_back(std::abs(h));
  }
  static double rms(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return v.empty() ? 0 : std::sqrt(s / static_cast<double>(v.size()));
  }
  static double pct(std::vector<double> v, double p) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
  }
  static double max(const std::vector<double>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }
};

struct RunResult {
  Config config;
  Stats all;
  std::map<std::string, Stats> bySegment;
  double ns_per_update = 0;
  std::uint64_t samples = 0, accelRejections = 0, magRejections = 0, recoveries = 0, saturations = 0, errors = 0;
  std::vector<std::array<double, 3>> series;  // t, tilt deg, heading deg (signed), decimated to 20 Hz
};

double threadCpuNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

fm::AhrsSettings settingsFor(const Config& c, double declination) {
  fm::AhrsSettings s;
  s.gain = c.gain;
  s.declination_rad = declination;
  s.maxSampleInterval_s = std::max(0.1, 3.0 / c.rate_Hz);
  if (c.variant == "no-reject") {
    s.accelRejection_rad = 0;
    s.accelMagnitudeTolerance = 1e9;
    s.magRejection_rad = 0;
    s.magFieldTolerance = 1e9;
    s.magDipTolerance_rad = 1e9;
  } else if (c.variant == "imu-only") {
    s.useMagnetometer = false;
  }
  return s;
}

std::vector<fl::ImuSample> idealSamples(const fm::FieldWalkTrajectory& traj, const fl::SensorScene& scene,
                                        double rate) {
  std::vector<fl::ImuSample> out;
  const auto n = static_cast<std::int64_t>(traj.options().duration_s * rate);
  for (std::int64_t i = 0; i < n; ++i) {
    const fl::Timestamp t{std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(i * 1e9 / rate)))};
    fl::ImuSample s = fm::sampleFromTruth(scene.at(t), t, 16 * fl::kStandardGravity_mps2, fl::degToRad(2000), true);
    // The magnetometer runs at ≤ 100 Hz on both chips: mark the samples that carry a new reading.
    const double magRate = std::min(rate, 100.0);
    s.hasMag = static_cast<std::int64_t>(i * magRate / rate) != static_cast<std::int64_t>((i - 1) * magRate / rate);
    out.push_back(s);
  }
  return out;
}

/// Samples through the real ICM-20948 driver against the simulator (ranges ±16 g, ±2000 °/s, mag 100 Hz).
std::vector<fl::ImuSample> driverSamples(const fm::FieldWalkTrajectory& traj, const fl::SensorScene& scene, double rate,
                                         std::string& error) {
  fd::ManualClock clock;
  fd::SimI2cBus bus(clock);
  fd::SimIcm20948 chip(scene, clock);
  chip.attachTo(bus);
  fd::Icm20948Config cfg;
  cfg.accelRange_g = 16;
  cfg.gyroRange_dps = 2000;
  cfg.sampleRate_Hz = rate;
  auto dev = fd::Icm20948::open(bus, clock, cfg);
  std::vector<fl::ImuSample> out;
  if (!dev) {
    error = dev.error().message;
    return out;
  }
  fd::LiveImuSource src(**dev, clock, std::chrono::microseconds(static_cast<int>(1e6 / rate / 8)));
  while (clock.now() < traj.end()) {
    const fd::ImuRead r = src.next(std::chrono::milliseconds(100));
    if (r.status == fd::ImuReadStatus::Sample) {
      out.push_back(r.sample);
    } else if (r.status == fd::ImuReadStatus::Fault) {
      error = r.error.message;
      return out;
    }
  }
  return out;
}

RunResult run(const Config& c, const fm::FieldWalkTrajectory& traj, const std::vector<fl::ImuSample>& samples) {
  RunResult r;
  r.config = c;
  const fm::AhrsSettings settings = settingsFor(c, traj.options().declination_rad);
  fm::AhrsState st;
  std::vector<fl::Quat> est(samples.size());
  // Timed loop: the filter only (ground truth and statistics are outside), on the thread's CPU clock. The
  // machine is shared, so the loop runs three times from the same start and the fastest pass counts (each
  // pass is bit-identical).
  double best = 1e300;
  for (int pass = 0; pass < 3; ++pass) {
    st = fm::AhrsState{};
    r.errors = 0;
    const double t0 = threadCpuNs();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!fm::update(st, settings, samples[i]).ok()) ++r.errors;
      est[i] = st.q_world_device;
    }
    best = std::min(best, threadCpuNs() - t0);
  }
  r.samples = samples.size();
  r.ns_per_update = best / static_cast<double>(std::max<std::size_t>(1, samples.size()));
  r.accelRejections = st.diag.accelRejections;
  r.magRejections = st.diag.magRejections;
  r.recoveries = st.diag.accelRecoveries + st.diag.magRecoveries;
  r.saturations = st.diag.gyroSaturations;
  double nextSeries = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t = samples[i].stamp.seconds();
    const fl::Quat truth = traj.at(samples[i].stamp).q_world_device;
    const double tilt = fl::radToDeg(fm::tiltError(est[i], truth));
    const double head = fl::radToDeg(fm::headingError(est[i], truth));
    if (t >= nextSeries) {
      r.series.push_back({t, tilt, head});
      nextSeries = t + 0.05;
    }
    if (t < 10) continue;  // settling
    r.all.add(tilt, head);
    r.bySegment[fm::FieldWalkTrajectory::segment(t)].add(tilt, head);
  }
  return r;
}

std::string fmt(double v, int prec = 2) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(prec);
  o << v;
  return o.str();
}

const std::vector<std::string> kSegments = {"slow-pan", "fast-turns", "walk", "magnet", "pitch-90", "still-end"};

cv::Scalar colourFor(std::size_t i) {
  static const cv::Scalar c[] = {{200, 60, 20}, {30, 140, 30}, {20, 20, 200}, {150, 0, 150},
                                 {0, 140, 200}, {90, 90, 90},  {200, 150, 0}, {0, 0, 0}};
  return c[i % 8];
}

void plotErrorVsTime(const std::vector<const RunResult*>& runs, double duration, const std::string& path) {
  const int w = 1400, h = 800, left = 70, right = 20, top = 40, mid = 400, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const double maxTilt = 10, maxHead = 20;
  auto x = [&](double t) { return left + static_cast<int>((w - left - right) * t / duration); };
  // Segment bands.
  const double bounds[] = {0, 8, 38, 52, 82, 100, 112, 120};
  const char* names[] = {"still", "slow pans", "fast turns", "walk", "magnet", "pitch -90", "still"};
  for (int i = 0; i < 7; ++i) {
    if (i % 2 == 1)
      cv::rectangle(img, {x(bounds[i]), top}, {x(bounds[i + 1]), h - bottom}, {240, 240, 240}, cv::FILLED);
    cv::putText(img, names[i], {x(bounds[i]) + 4, top - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1);
  }
  auto panel = [&](int y0, int y1, double vmax, int channel, const std::string& label) {
    cv::rectangle(img, {left, y0}, {w - right, y1}, {0, 0, 0}, 1);
    for (int k = 0; k <= 4; ++k) {
      const int y = y1 - (y1 - y0) * k / 4;
      cv::line(img, {left - 4, y}, {left, y}, {0, 0, 0}, 1);
      cv::putText(img, fmt(vmax * k / 4, 1), {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1);
    }
    cv::putText(img, label, {left + 8, y0 + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      std::vector<cv::Point> pts;
      for (const auto& s : runs[r]->series) {
        const double v = std::min(vmax, std::abs(s[static_cast<std::size_t>(channel)]));
        pts.emplace_back(x(s[0]), y1 - static_cast<int>((y1 - y0) * v / vmax));
      }
      cv::polylines(img, pts, false, colourFor(r), 1, cv::LINE_AA);
    }
  };
  panel(top, mid - 10, maxTilt, 1, "tilt error (deg)");
  panel(mid + 10, h - bottom, maxHead, 2, "|heading error| (deg)");
  for (int t = 0; t <= static_cast<int>(duration); t += 10) {
    cv::putText(img, std::to_string(t), {x(t) - 8, h - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1);
  }
  cv::putText(img, "time (s)", {w / 2, h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& c = runs[r]->config;
    const std::string l = c.variant + " " + fmt(c.rate_Hz, 0) + " Hz gain " + fmt(c.gain, 2);
    cv::putText(img, l, {w - 330, top + 40 + 18 * static_cast<int>(r)}, cv::FONT_HERSHEY_SIMPLEX, 0.45, colourFor(r),
                1);
  }
  cv::imwrite(path, img);
}

void plotErrorVsCost(const std::vector<RunResult>& runs, const std::string& path) {
  const int w = 1000, h = 700, left = 80, right = 220, top = 30, bottom = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double maxCost = 0, maxErr = 0;
  for (const auto& r : runs) {
    // Cost per second of data: ns/update × rate.
    maxCost = std::max(maxCost, r.ns_per_update * r.config.rate_Hz / 1e3);
    maxErr = std::max(maxErr, Stats::rms(r.all.heading));
  }
  maxCost *= 1.1;
  maxErr = std::min(maxErr * 1.1, 60.0);
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, {0, 0, 0}, 1);
  std::map<std::string, int> variantIndex;
  for (const auto& r : runs) {
    const int vi = variantIndex.emplace(r.config.variant, static_cast<int>(variantIndex.size())).first->second;
    const double cost = r.ns_per_update * r.config.rate_Hz / 1e3;
    const double err = std::min(Stats::rms(r.all.heading), maxErr);
    const cv::Point p(left + static_cast<int>((w - left - right) * cost / maxCost),
                      h - bottom - static_cast<int>((h - top - bottom) * err / maxErr));
    cv::circle(img, p, 5, colourFor(static_cast<std::size_t>(vi)), cv::FILLED, cv::LINE_AA);
    cv::putText(img, fmt(r.config.rate_Hz, 0) + "Hz k" + fmt(r.config.gain, 1), p + cv::Point(6, -4),
                cv::FONT_HERSHEY_SIMPLEX, 0.33, {60, 60, 60}, 1);
  }
  for (int k = 0; k <= 4; ++k) {
    const int y = h - bottom - (h - top - bottom) * k / 4;
    cv::putText(img, fmt(maxErr * k / 4, 1), {10, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1);
    const int xx = left + (w - left - right) * k / 4;
    cv::putText(img, fmt(maxCost * k / 4, 1), {xx - 10, h - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1);
  }
  cv::putText(img, "filter cost (us of CPU per second of data)", {left + 120, h - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              {0, 0, 0}, 1);
  cv::putText(img, "RMS heading error (deg)", {left + 8, top + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  for (const auto& [name, vi] : variantIndex) {
    cv::circle(img, {w - right + 20, top + 20 + 22 * vi}, 5, colourFor(static_cast<std::size_t>(vi)), cv::FILLED);
    cv::putText(img, name, {w - right + 32, top + 25 + 22 * vi}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  }
  cv::imwrite(path, img);
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-imueval: AHRS heading/tilt error against run time on a synthetic field walk"};
  std::string out = "build/report-imu";
  std::string rates = "50,100,200,400";
  std::string gains = "0.1,0.5,1.5,4";
  std::string variants = "full,no-reject,imu-only";
  bool throughDriver = false;
  std::uint64_t seed = 1;
  app.add_option("--out", out, "report directory");
  app.add_option("--rates", rates, "sample rates (Hz), comma-separated");
  app.add_option("--gains", gains, "filter gains, comma-separated");
  app.add_option("--variants", variants, "full,no-reject,imu-only");
  app.add_flag("--through-driver", throughDriver, "sample through the ICM-20948 driver and register simulator");
  app.add_option("--seed", seed, "sensor noise seed");
  CLI11_PARSE(app, argc, argv);

  std::vector<double> rateList, gainList;
  try {
    rateList = parseList(rates);
    gainList = parseList(gains);
  } catch (const std::exception&) {
    std::cerr << "facelight-imueval: --rates and --gains take comma-separated numbers\n";
    return 2;
  }
  std::vector<std::string> variantList;
  {
    std::stringstream ss(variants);
    std::string v;
    while (std::getline(ss, v, ',')) {
      if (v != "full" && v != "no-reject" && v != "imu-only") {
        std::cerr << "facelight-imueval: unknown variant '" << v << "'\n";
        return 2;
      }
      variantList.push_back(v);
    }
  }
  for (double r : rateList) {
    if (!(r >= 5 && r <= 1100)) {
      std::cerr << "facelight-imueval: rate " << r << " Hz outside 5..1100\n";
      return 2;
    }
  }
  std::filesystem::create_directories(out);

  const fm::FieldWalkTrajectory traj;
  fm::SensorErrorModel errors;
  errors.seed = seed;
  const fm::SyntheticSensorScene scene(traj, errors);

  std::vector<RunResult> results;
  for (double rate : rateList) {
    std::string err;
    const std::vector<fl::ImuSample> samples =
        throughDriver ? driverSamples(traj, scene, rate, err) : idealSamples(traj, scene, rate);
    if (!err.empty()) {
      std::cerr << "facelight-imueval: driver path at " << rate << " Hz: " << err << "\n";
      return 1;
    }
    for (const std::string& v : variantList) {
      for (double g : gainList) results.push_back(run(Config{rate, g, v}, traj, samples));
    }
  }

  // ---- tables ----
  std::ofstream csv(out + "/imueval_summary.csv");
  csv << "variant,rate_Hz,gain,samples,ns_per_update,us_cpu_per_s,tilt_rms_deg,tilt_p95_deg,tilt_max_deg,"
         "heading_rms_deg,heading_p95_deg,heading_max_deg";
  for (const auto& s : kSegments) csv << ",heading_rms_" << s << ",tilt_rms_" << s;
  csv << ",accel_rejections,mag_rejections,recoveries,gyro_saturations,refused_samples\n";
  std::ostringstream md;
  md << "# AHRS error against run time — field-walk trajectory ("
     << (throughDriver ? "through ICM-20948 driver + "
                         "register simulator"
                       : "ideal samples")
     << ", seed " << seed << ")\n\n"
     << "Errors after 10 s of settling, in degrees; cost is the filter update alone (thread CPU time, best of 3).\n"
     << "Command: `facelight-imueval --rates " << rates << " --gains " << gains << " --variants " << variants
     << (throughDriver ? " --through-driver" : "") << "`\n\n"
     << "| variant | rate Hz | gain | ns/update | tilt RMS | tilt max | heading RMS | heading p95 | heading max |"
        " heading RMS fast-turns | walk | magnet | pitch-90 |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : results) {
    const auto& c = r.config;
    csv << c.variant << "," << c.rate_Hz << "," << c.gain << "," << r.samples << "," << fmt(r.ns_per_update, 1) << ","
        << fmt(r.ns_per_update * c.rate_Hz / 1e3, 2) << "," << fmt(Stats::rms(r.all.tilt), 4) << ","
        << fmt(Stats::pct(r.all.tilt, 0.95), 4) << "," << fmt(Stats::max(r.all.tilt), 4) << ","
        << fmt(Stats::rms(r.all.heading), 4) << "," << fmt(Stats::pct(r.all.heading, 0.95), 4) << ","
        << fmt(Stats::max(r.all.heading), 4);
    for (const auto& s : kSegments) {
      auto it = r.bySegment.find(s);
      csv << "," << fmt(it == r.bySegment.end() ? 0 : Stats::rms(it->second.heading), 4) << ","
          << fmt(it == r.bySegment.end() ? 0 : Stats::rms(it->second.tilt), 4);
    }
    csv << "," << r.accelRejections << "," << r.magRejections << "," << r.recoveries << "," << r.saturations << ","
        << r.errors << "\n";
    auto seg = [&](const char* s) {
      auto it = r.bySegment.find(s);
      return fmt(it == r.bySegment.end() ? 0 : Stats::rms(it->second.heading));
    };
    md << "| " << c.variant << " | " << fmt(c.rate_Hz, 0) << " | " << fmt(c.gain, 2) << " | " << fmt(r.ns_per_update, 0)
       << " | " << fmt(Stats::rms(r.all.tilt)) << " | " << fmt(Stats::max(r.all.tilt)) << " | "
       << fmt(Stats::rms(r.all.heading)) << " | " << fmt(Stats::pct(r.all.heading, 0.95)) << " | "
       << fmt(Stats::max(r.all.heading)) << " | " << seg("fast-turns") << " | " << seg("walk") << " | " << seg("magnet")
       << " | " << seg("pitch-90") << " |\n";
  }
  std::ofstream(out + "/imueval.md") << md.str();
  std::cout << md.str();

  // ---- time series and plots: the default gain (closest to 0.5) of every variant at 200 Hz (or the first rate) ----
  const double plotRate = std::find(rateList.begin(), rateList.end(), 200.0) != rateList.end() ? 200.0 : rateList[0];
  double plotGain = gainList[0];
  for (double g : gainList) {
    if (std::abs(g - 0.5) < std::abs(plotGain - 0.5)) plotGain = g;
  }
  std::vector<const RunResult*> plotted;
  for (const auto& r : results) {
    if (r.config.rate_Hz == plotRate && r.config.gain == plotGain) plotted.push_back(&r);
  }
  std::ofstream ts(out + "/imueval_timeseries.csv");
  ts << "variant,rate_Hz,gain,t_s,tilt_deg,heading_deg\n";
  for (const RunResult* r : plotted) {
    for (const auto& s : r->series) {
      ts << r->config.variant << "," << r->config.rate_Hz << "," << r->config.gain << "," << fmt(s[0], 3) << ","
         << fmt(s[1], 4) << "," << fmt(s[2], 4) << "\n";
    }
  }
  plotErrorVsTime(plotted, traj.options().duration_s, out + "/imueval_error_vs_time.png");
  plotErrorVsCost(results, out + "/imueval_error_vs_cost.png");
  std::cout << "\nwrote " << out << "/imueval.md, imueval_summary.csv, imueval_timeseries.csv, "
            << "imueval_error_vs_time.png, imueval_error_vs_cost.png\n";
  return 0;
}
