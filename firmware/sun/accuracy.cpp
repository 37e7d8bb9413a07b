// Error against run time of the cheap solar series (Meeus ch. 25, as the NOAA calculator) vs NREL SPA.
// For each latitude, every `stepMinutes` through the year with the sun above the horizon (SPA e0 > 0), the angle
// between the two geometric (unrefracted) sun directions. Both algorithms are timed over the same sweep with a
// thread CPU clock (Google Benchmark figures: tests/geo/bench_solar).
#include "accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facelight/geo/solar.hpp"
#include "facelight/geo/spa.hpp"

namespace facelight::sun {
namespace {

using namespace facelight::geo;

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct LatitudeStats {
  double latitude_deg = 0;
  std::size_t samples = 0;
  double maxAngle_deg = 0;
  double sumSq = 0;
  double maxZenith_deg = 0;
  double maxAzimuthOnSky_deg = 0;  ///< |Δazimuth|·sin(zenith): the azimuth error's size on the sky
  double p99_deg = 0;
  std::vector<double> dailyMax_deg;
};

void drawPlot(const std::vector<LatitudeStats>& stats, int year, const std::string& path) {
  const int w = 1000, h = 560, left = 80, right = 190, top = 40, bottom = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double ymax = 0;
  for (const auto& s : stats)
    for (double v : s.dailyMax_deg) ymax = std::max(ymax, v);
  ymax = std::max(1e-4, std::ceil(ymax / 0.002) * 0.002);
  const int pw = w - left - right, ph = h - top - bottom;
  const std::size_t days = stats.empty() ? 1 : std::max<std::size_t>(1, stats.front().dailyMax_deg.size());
  auto px = [&](double day) { return left + static_cast<int>(day / days * pw); };
  auto py = [&](double v) { return top + ph - static_cast<int>(v / ymax * ph); };
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, cv::Scalar(0, 0, 0), 1);
  for (int i = 0; i <= 5; ++i) {
    const double v = ymax * i / 5;
    cv::line(img, {left, py(v)}, {left + pw, py(v)}, cv::Scalar(225, 225, 225), 1);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4f", v);
    cv::putText(img, buf, {8, py(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (int m = 0; m <= 12; ++m) {
    const double day = m * days / 12.0;
    cv::line(img, {px(day), top + ph}, {px(day), top + ph + 5}, cv::Scalar(0, 0, 0), 1);
  }
  char title[160];
  std::snprintf(title, sizeof title, "fast solar series vs NREL SPA, %d: daily max angular error (deg)", year);
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "day of year (ticks: months)", {left + pw / 2 - 100, h - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const cv::Scalar colours[] = {{180, 30, 30}, {30, 140, 30}, {30, 30, 200}, {0, 140, 200},
                                {160, 0, 160}, {120, 120, 0}, {0, 0, 0},     {90, 90, 220}};
  for (std::size_t i = 0; i < stats.size(); ++i) {
    const cv::Scalar c = colours[i % 8];
    cv::Point prev{-1, -1};
    for (std::size_t d = 0; d < stats[i].dailyMax_deg.size(); ++d) {
      const double v = stats[i].dailyMax_deg[d];
      if (v < 0) {  // no daylight that day (polar night)
        prev = {-1, -1};
        continue;
      }
      const cv::Point p{px(d + 0.5), py(v)};
      if (prev.x >= 0) cv::line(img, prev, p, c, 1, cv::LINE_AA);
      prev = p;
    }
    char label[32];
    std::snprintf(label, sizeof label, "lat %+.2f", stats[i].latitude_deg);
    const int ly = top + 20 + static_cast<int>(i) * 22;
    cv::line(img, {left + pw + 15, ly - 4}, {left + pw + 45, ly - 4}, c, 2);
    cv::putText(img, label, {left + pw + 52, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::imwrite(path, img);
}

}  // namespace

int runAccuracy(const AccuracyOptions& options) {
  std::vector<LatitudeStats> stats;
  const int daysInYear = isLeapYear(options.year) ? 366 : 365;
  double spaSeconds = 0;
  double fastSeconds = 0;
  std::size_t evaluations = 0;
  for (double lat : options.latitudes_deg) {
    LatitudeStats s;
    s.latitude_deg = lat;
    s.dailyMax_deg.assign(daysInYear, -1.0);
    std::vector<double> errors;
    // Inputs first, then each algorithm over all of them in one timed block (thread CPU time, so other jobs on
    // the machine do not inflate it), then the comparison.
    std::vector<SpaInput> inputs;
    std::vector<int> dayIndex;
    int month = 1;
    int day = 1;
    for (int dayOfYear = 0; dayOfYear < daysInYear; ++dayOfYear) {
      for (int minute = 0; minute < 1440; minute += options.stepMinutes) {
        SpaInput in;
        in.utc = CivilTime{options.year, month, day, minute / 60, minute % 60, 0.0};
        in.latitude_deg = lat;
        in.longitude_deg = options.longitude_deg;
        in.deltaT_s = estimateDeltaT_s(options.year, month);
        inputs.push_back(in);
        dayIndex.push_back(dayOfYear);
      }
      if (++day > daysInMonth(options.year, month)) {
        day = 1;
        ++month;
      }
    }
    std::vector<SpaResult> spa(inputs.size());
    std::vector<FastSolarResult> fast(inputs.size());
    const double t0 = threadCpuSeconds();
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      Result<SpaResult> a = computeSpa(inputs[i]);
      if (!a) {
        std::cerr << "facelight-sun accuracy: " << a.error().message << "\n";
        return 1;
      }
      spa[i] = *a;
    }
    const double t1 = threadCpuSeconds();
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      Result<FastSolarResult> b = computeFastSolar(inputs[i]);
      if (!b) {
        std::cerr << "facelight-sun accuracy: " << b.error().message << "\n";
        return 1;
      }
      fast[i] = *b;
    }
    const double t2 = threadCpuSeconds();
    spaSeconds += t1 - t0;
    fastSeconds += t2 - t1;
    evaluations += inputs.size();
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const SpaResult& a = spa[i];
      const FastSolarResult& b = fast[i];
      if (a.e0_deg <= 0) continue;
      const Vec3 da = enuFromAzimuthZenith(degToRad(a.azimuth_deg), degToRad(a.zenith0_deg));
      const Vec3 db = enuFromAzimuthZenith(degToRad(b.azimuth_deg), degToRad(b.zenith0_deg));
      const double err = radToDeg(angleBetween(da, db));
      errors.push_back(err);
      s.maxAngle_deg = std::max(s.maxAngle_deg, err);
      s.sumSq += err * err;
      s.maxZenith_deg = std::max(s.maxZenith_deg, std::abs(a.zenith0_deg - b.zenith0_deg));
      s.maxAzimuthOnSky_deg =
          std::max(s.maxAzimuthOnSky_deg,
                   std::abs(std::remainder(a.azimuth_deg - b.azimuth_deg, 360.0)) * std::sin(degToRad(a.zenith0_deg)));
      const int d = dayIndex[i];
      s.dailyMax_deg[static_cast<std::size_t>(d)] = std::max(s.dailyMax_deg[static_cast<std::size_t>(d)], err);
    }
    s.samples = errors.size();
    if (!errors.empty()) {
      std::sort(errors.begin(), errors.end());
      s.p99_deg = errors[std::min(errors.size() - 1, static_cast<std::size_t>(0.99 * errors.size()))];
    }
    stats.push_back(std::move(s));
  }
  const double spaNs = 1e9 * spaSeconds / static_cast<double>(evaluations);
  const double fastNs = 1e9 * fastSeconds / static_cast<double>(evaluations);

  char line[256];
  std::string md;
  md += "# Fast solar series vs NREL SPA\n\n";
  std::snprintf(line, sizeof line,
                "Year %d, every %d min, longitude %.2f°, sun above the horizon; angle between the geometric sun "
                "directions. Run time per evaluation (thread CPU time over the sweep, %zu evaluations each): "
                "SPA %.0f ns, fast %.0f ns (%.1f× cheaper).\n\n",
                options.year, options.stepMinutes, options.longitude_deg, evaluations, spaNs, fastNs, spaNs / fastNs);
  md += line;
  md += "| latitude ° | samples | max ° | RMS ° | p99 ° | max zenith ° | max azimuth on sky ° |\n";
  md += "|---:|---:|---:|---:|---:|---:|---:|\n";
  std::string csv =
      "latitude_deg,samples,max_deg,rms_deg,p99_deg,max_zenith_deg,max_azimuth_on_sky_deg,spa_ns,fast_ns\n";
  double overall = 0;
  for (const auto& s : stats) {
    const double rms = s.samples ? std::sqrt(s.sumSq / static_cast<double>(s.samples)) : 0.0;
    overall = std::max(overall, s.maxAngle_deg);
    std::snprintf(line, sizeof line, "| %+.2f | %zu | %.5f | %.5f | %.5f | %.5f | %.5f |\n", s.latitude_deg, s.samples,
                  s.maxAngle_deg, rms, s.p99_deg, s.maxZenith_deg, s.maxAzimuthOnSky_deg);
    md += line;
    std::snprintf(line, sizeof line, "%.2f,%zu,%.7f,%.7f,%.7f,%.7f,%.7f,%.1f,%.1f\n", s.latitude_deg, s.samples,
                  s.maxAngle_deg, rms, s.p99_deg, s.maxZenith_deg, s.maxAzimuthOnSky_deg, spaNs, fastNs);
    csv += line;
  }
  std::snprintf(line, sizeof line,
                "\nWorst case %.5f° — the daemon needs ~0.01° (the face estimate is good to degrees); SPA's "
                "±0.0003° is for field staff and tests.\n",
                overall);
  md += line;
  std::cout << md;

  if (!options.outDir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.outDir, ec);
    if (ec) {
      std::cerr << "facelight-sun accuracy: cannot create " << options.outDir << ": " << ec.message() << "\n";
      return 1;
    }
    const std::filesystem::path dir(options.outDir);
    std::ofstream(dir / "accuracy.md") << md;
    std::ofstream(dir / "accuracy.csv") << csv;
    std::ofstream daily(dir / "accuracy_daily.csv");
    daily << "day_of_year";
    for (const auto& s : stats) daily << ",lat_" << s.latitude_deg;
    daily << "\n";
    for (int d = 0; d < daysInYear; ++d) {
      daily << d + 1;
      for (const auto& s : stats) daily << "," << s.dailyMax_deg[d];
      daily << "\n";
    }
    drawPlot(stats, options.year, (dir / "accuracy.png").string());
    if (!daily) {
      std::cerr << "facelight-sun accuracy: cannot write " << (dir / "accuracy_daily.csv").string() << "\n";
      return 1;
    }
    std::cout << "wrote " << (dir / "accuracy.{md,csv,png}").string() << " and accuracy_daily.csv\n";
  }
  return 0;
}

}  // namespace facelight::sun
