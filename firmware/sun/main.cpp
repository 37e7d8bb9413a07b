// facelight-sun: the sun's position for field staff.
//   facelight-sun --lat DEG --lon DEG --time ISO8601 [--elevation M --pressure MBAR --temperature C]
//                 [--delta-t S --delta-ut1 S --algorithm spa|fast --all]
// prints `zenith_deg=... azimuth_deg=...` (topocentric, refraction-corrected, azimuth clockwise from true north).
//   facelight-sun accuracy [--year Y --step-min N --out DIR]
// measures the cheap algorithm's error and both algorithms' run time against SPA (see accuracy.cpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "accuracy.hpp"
#include "facelight/geo/solar.hpp"
#include "facelight/geo/spa.hpp"
#include "facelight/geo/time.hpp"

namespace {

using namespace facelight;
using namespace facelight::geo;

int printPosition(const SpaInput& in, SolarAlgorithm algorithm, bool all) {
  if (algorithm == SolarAlgorithm::Fast) {
    Result<FastSolarResult> r = computeFastSolar(in);
    if (!r) {
      std::cerr << "facelight-sun: " << r.error().message << "\n";
      return 2;
    }
    std::printf("zenith_deg=%.6f azimuth_deg=%.6f\n", r->zenith_deg, r->azimuth_deg);
    if (all)
      std::printf("algorithm=fast zenith_no_refraction_deg=%.6f declination_deg=%.6f\n", r->zenith0_deg,
                  r->declination_deg);
    return 0;
  }
  Result<SpaResult> r = computeSpa(in);
  if (!r) {
    std::cerr << "facelight-sun: " << r.error().message << "\n";
    return 2;
  }
  std::printf("zenith_deg=%.6f azimuth_deg=%.6f\n", r->zenith_deg, r->azimuth_deg);
  if (all) {
    const SunPosition sun = sunPositionFromSpa(*r);
    std::printf("algorithm=spa utc=%s delta_t_s=%.3f jd=%.6f\n", formatIso8601(in.utc).c_str(), in.deltaT_s, r->jd);
    std::printf("elevation_deg=%.6f elevation_no_refraction_deg=%.6f refraction_deg=%.6f above_horizon=%d\n", r->e_deg,
                r->e0_deg, r->deltaE_deg, sun.aboveHorizon ? 1 : 0);
    std::printf("declination_deg=%.6f right_ascension_deg=%.6f hour_angle_deg=%.6f equation_of_time_min=%.4f\n",
                r->deltaPrime_deg, r->alphaPrime_deg, r->hPrime_deg, r->equationOfTime_min);
    std::printf("earth_sun_distance_au=%.9f enu=%.9f,%.9f,%.9f\n", r->r_au, sun.directionEnu.x(), sun.directionEnu.y(),
                sun.directionEnu.z());
    Result<SunTimes> times = computeSunTimes(in, 0.0);
    if (times) {
      auto hhmmss = [](const std::optional<double>& h) {
        if (!h) return std::string("none");
        const int s = static_cast<int>(*h * 3600.0);
        char buf[32];
        std::snprintf(buf, sizeof buf, "%02d:%02d:%02dZ", s / 3600, (s / 60) % 60, s % 60);
        return std::string(buf);
      };
      std::printf("sunrise=%s transit=%s sunset=%s%s\n", hhmmss(times->sunrise_h).c_str(),
                  hhmmss(times->transit_h).c_str(), hhmmss(times->sunset_h).c_str(),
                  times->polarDay ? " polar_day=1" : (times->polarNight ? " polar_night=1" : ""));
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-sun: topocentric sun position (NREL SPA) for a site and an ISO-8601 time"};
  app.require_subcommand(0, 1);
  std::optional<double> lat;
  std::optional<double> lon;
  std::string time;
  SpaInput in;
  std::optional<double> deltaT;
  std::string algorithmName = "spa";
  bool all = false;
  app.add_option("--lat", lat, "latitude, degrees, north positive, [-90, 90]");
  app.add_option("--lon", lon, "longitude, degrees, east positive, [-180, 180]");
  app.add_option("--time", time, "ISO-8601 time with zone, e.g. 2026-06-21T12:00:00+02:00 or ...Z");
  app.add_option("--elevation", in.elevation_m, "site elevation above sea level, metres")->capture_default_str();
  app.add_option("--pressure", in.pressure_mbar, "annual mean pressure, mbar (hPa)")->capture_default_str();
  app.add_option("--temperature", in.temperature_C, "annual mean temperature, degrees C")->capture_default_str();
  app.add_option("--delta-t", deltaT, "TT - UT1, seconds (default: Espenak & Meeus estimate for the date)");
  app.add_option("--delta-ut1", in.deltaUt1_s, "UT1 - UTC, seconds (IERS Bulletin A)")->capture_default_str();
  app.add_option("--algorithm", algorithmName, "spa (±0.0003°) or fast (Meeus low-accuracy, ~0.01°)")
      ->check(CLI::IsMember({"spa", "fast"}))
      ->capture_default_str();
  app.add_flag("--all", all, "also print elevation, refraction, declination, hour angle, ENU vector");

  facelight::sun::AccuracyOptions acc;
  CLI::App* accuracy = app.add_subcommand("accuracy", "error of the fast algorithm vs SPA over a year, and run time");
  accuracy->add_option("--year", acc.year, "year to sweep")->capture_default_str()->check(CLI::Range(1900, 2100));
  accuracy->add_option("--step-min", acc.stepMinutes, "time step, minutes")
      ->capture_default_str()
      ->check(CLI::Range(1, 1440));
  accuracy->add_option("--lon", acc.longitude_deg, "longitude of every site, degrees")->capture_default_str();
  accuracy->add_option("--out", acc.outDir, "write accuracy.csv, accuracy.md, accuracy_daily.csv, accuracy.png here");

  CLI11_PARSE(app, argc, argv);
  if (accuracy->parsed()) return facelight::sun::runAccuracy(acc);

  std::string missing;
  if (!lat) missing += " --lat";
  if (!lon) missing += " --lon";
  if (time.empty()) missing += " --time";
  if (!missing.empty()) {
    std::cerr << "facelight-sun: missing" << missing << " (see --help)\n";
    return 2;
  }
  Result<CivilTime> utc = parseIso8601(time);
  if (!utc) {
    std::cerr << "facelight-sun: --time: " << utc.error().message << "\n";
    return 2;
  }
  in.utc = *utc;
  in.latitude_deg = *lat;
  in.longitude_deg = *lon;
  in.deltaT_s = deltaT ? *deltaT : estimateDeltaT_s(in.utc.year, in.utc.month);
  return printPosition(in, algorithmName == "fast" ? SolarAlgorithm::Fast : SolarAlgorithm::Spa, all);
}
