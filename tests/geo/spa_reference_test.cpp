// NREL SPA against the report's reference case (../shared/data/reference/spa_reference.txt): every value the
// file lists, parsed from the file itself, so a value we do not check makes the test fail.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "facelight/geo/spa.hpp"

namespace facelight::geo {
namespace {

struct Printed {
  double value = 0;
  double halfUlp = 0;  ///< half a unit of the last printed digit
};

Printed parsePrinted(const std::string& s) {
  Printed p;
  p.value = std::stod(s);
  // Decimals after the point, corrected by an exponent (2.401826e+01 has 6 − 1 = 5 decimals).
  const auto e = s.find_first_of("eE");
  const std::string mant = s.substr(0, e);
  const auto dot = mant.find('.');
  int decimals = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
  if (e != std::string::npos) decimals -= std::stoi(s.substr(e + 1));
  p.halfUlp = 0.5 * std::pow(10.0, -decimals);
  return p;
}

class SpaReference : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = std::string(FACELIGHT_SHARED_DIR) + "/data/reference/spa_reference.txt";
    std::ifstream f(path);
    if (!f) GTEST_SKIP() << "SPA reference data not found at " << path << " (the shared data folder is absent)";
    std::string line;
    std::string section;
    const std::regex assign(R"(([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(-?[0-9][0-9.]*(?:[eE][-+]?[0-9]+)?))");
    const std::regex clock(R"(^\s*(Sunrise|Sunset):\s+(\d\d):(\d\d):(\d\d) Local Time)");
    const std::regex colon(R"(^\s*([A-Za-z][A-Za-z ]*?):\s+(-?[0-9][0-9.]*(?:[eE][-+]?[0-9]+)?)(\s|$))");
    while (std::getline(f, line)) {
      if (line.rfind("INPUTS", 0) == 0) section = "in";
      if (line.rfind("EXPECTED OUTPUT", 0) == 0) section = "out";
      if (line.rfind("INTERMEDIATE VALUES", 0) == 0) section = "mid";
      if (line.rfind("SOURCES", 0) == 0) section = "";
      if (section == "in" || section == "mid") {
        for (std::sregex_iterator it(line.begin(), line.end(), assign), end; it != end; ++it)
          (section == "in" ? inputs_ : mid_)[(*it)[1]] = parsePrinted((*it)[2]);
      } else if (section == "out") {
        std::smatch m;
        if (std::regex_search(line, m, colon)) out_[m[1]] = parsePrinted(m[2]);
        if (std::regex_search(line, m, clock))
          clock_[m[1]] = std::stoi(m[2]) * 3600 + std::stoi(m[3]) * 60 + std::stoi(m[4]);
      }
      if (line.find("equation of time") != std::string::npos) {
        std::smatch m;
        if (std::regex_search(line, m, std::regex(R"(=\s*(-?[0-9.]+)\s*min)"))) eot_ = parsePrinted(m[1]);
      }
    }
    ASSERT_FALSE(inputs_.empty());
    ASSERT_FALSE(mid_.empty());
    ASSERT_FALSE(out_.empty());
    SpaInput in;
    // The file gives local standard time and a zone; UTC = local − timezone.
    const double tz = inputs_.at("timezone").value;
    in.utc.year = static_cast<int>(inputs_.at("year").value);
    in.utc.month = static_cast<int>(inputs_.at("month").value);
    in.utc.day = static_cast<int>(inputs_.at("day").value);
    in.utc.hour = static_cast<int>(inputs_.at("hour").value - tz);  // 12 + 7 = 19, same day for this case
    in.utc.minute = static_cast<int>(inputs_.at("minute").value);
    in.utc.second = inputs_.at("second").value;
    ASSERT_GE(in.utc.hour, 0);
    ASSERT_LE(in.utc.hour, 23);
    in.deltaUt1_s = inputs_.at("delta_ut1").value;
    in.deltaT_s = inputs_.at("delta_t").value;
    in.longitude_deg = inputs_.at("longitude").value;
    in.latitude_deg = inputs_.at("latitude").value;
    in.elevation_m = inputs_.at("elevation").value;
    in.pressure_mbar = inputs_.at("pressure").value;
    in.temperature_C = inputs_.at("temperature").value;
    in.atmosRefract_deg = inputs_.at("atmos_refract").value;
    in.surface = SpaSurface{inputs_.at("slope").value, inputs_.at("azm_rotation").value};
    Result<SpaResult> r = computeSpa(in);
    ASSERT_TRUE(r.ok()) << r.error().message;
    r_ = *r;
    Result<SunTimes> times = computeSunTimes(in, tz);
    ASSERT_TRUE(times.ok()) << times.error().message;
    times_ = *times;
  }

  std::map<std::string, Printed> inputs_, mid_, out_;
  std::map<std::string, int> clock_;  ///< Sunrise/Sunset, local seconds of day as printed (truncated)
  Printed eot_{};
  SpaResult r_;
  SunTimes times_;
};

// Each value must match to the bound we claim (1e-5° or better for angles), or to half a unit of its last printed
// digit where the file prints fewer digits than that.
void expectPrinted(const char* name, double ours, const Printed& ref, double bound) {
  EXPECT_NEAR(ours, ref.value, std::max(bound, ref.halfUlp * (1 + 1e-9))) << name;
}

TEST_F(SpaReference, EveryIntermediateValue) {
  // The file's JC, JCE and JME were derived from the JD as printed (2452930.312847, 6 decimals), so they carry
  // that rounding (0.5e-6 day); every other value agrees with the unrounded JD.
  constexpr double kJdRounding = 0.5e-6;
  const std::map<std::string, std::pair<double, double>> ours = {
      // name in the file → (our value, the bound we claim)
      {"JD", {r_.jd, 1e-6}},
      {"JC", {r_.jc, kJdRounding / 36525.0}},
      {"JDE", {r_.jde, 1e-6}},
      {"JCE", {r_.jce, kJdRounding / 36525.0}},
      {"JME", {r_.jme, kJdRounding / 365250.0}},
      {"L", {r_.l_deg, 1e-9}},
      {"B", {r_.b_deg, 1e-9}},
      {"R", {r_.r_au, 1e-9}},
      {"Theta", {r_.theta_deg, 1e-9}},
      {"beta", {r_.beta_deg, 1e-9}},
      {"X0", {r_.x0_deg, 1e-5}},
      {"X1", {r_.x1_deg, 1e-5}},
      {"X2", {r_.x2_deg, 1e-5}},
      {"X3", {r_.x3_deg, 1e-5}},
      {"X4", {r_.x4_deg, 1e-5}},
      {"dPsi", {r_.deltaPsi_deg, 1e-7}},
      {"dEpsilon", {r_.deltaEpsilon_deg, 1e-7}},
      {"epsilon0", {r_.epsilon0_arcsec, 1e-5}},
      {"epsilon", {r_.epsilon_deg, 1e-5}},
      {"dTau", {r_.deltaTau_deg, 1e-5}},
      {"lamda", {r_.lambda_deg, 1e-9}},
      {"v0", {r_.nu0_deg, 1e-5}},
      {"v", {r_.nu_deg, 1e-5}},
      {"alpha", {r_.alpha_deg, 1e-5}},
      {"delta", {r_.delta_deg, 1e-5}},
      {"H", {r_.h_deg, 1e-5}},
      {"xi", {r_.xi_deg, 1e-5}},
      {"dAlpha", {r_.deltaAlpha_deg, 1e-5}},
      {"alpha_prime", {r_.alphaPrime_deg, 1e-5}},
      {"delta_prime", {r_.deltaPrime_deg, 1e-5}},
      {"H_prime", {r_.hPrime_deg, 1e-5}},
      {"e0", {r_.e0_deg, 1e-5}},
      {"de", {r_.deltaE_deg, 1e-5}},
      {"e", {r_.e_deg, 1e-5}},
      {"theta", {r_.zenith_deg, 1e-5}},
      {"Gamma", {r_.astronomersAzimuth_deg, 1e-5}},
      {"Phi", {r_.azimuth_deg, 1e-5}},
  };
  for (const auto& [name, ref] : mid_) {
    const auto it = ours.find(name);
    ASSERT_NE(it, ours.end()) << "the reference lists " << name << " but the test does not check it";
    expectPrinted(name.c_str(), it->second.first, ref, it->second.second);
  }
  EXPECT_EQ(mid_.size(), ours.size()) << "a value we check is missing from the reference file";
  ASSERT_GT(eot_.halfUlp, 0) << "equation of time missing from the reference";
  expectPrinted("equation of time", r_.equationOfTime_min, eot_, 0.005);
}

TEST_F(SpaReference, ExpectedOutputBlock) {
  const std::map<std::string, std::pair<double, double>> ours = {
      {"Julian Day", {r_.jd, 1e-6}},
      {"L", {r_.l_deg, 1e-5}},
      {"B", {r_.b_deg, 1e-9}},
      {"R", {r_.r_au, 1e-6}},
      {"H", {r_.h_deg, 1e-5}},
      {"Delta Psi", {r_.deltaPsi_deg, 1e-7}},
      {"Delta Epsilon", {r_.deltaEpsilon_deg, 1e-7}},
      {"Epsilon", {r_.epsilon_deg, 1e-5}},
      {"Zenith", {r_.zenith_deg, 1e-5}},
      {"Azimuth", {r_.azimuth_deg, 1e-5}},
      {"Incidence", {r_.incidence_deg.value_or(-1), 1e-5}},
  };
  for (const auto& [name, ref] : out_) {
    const auto it = ours.find(name);
    ASSERT_NE(it, ours.end()) << "the reference lists " << name << " but the test does not check it";
    expectPrinted(name.c_str(), it->second.first, ref, it->second.second);
  }
  EXPECT_EQ(out_.size(), ours.size());
}

TEST_F(SpaReference, SunriseAndSunset) {
  // spa_tester prints whole seconds by truncation, so our time must fall in [printed, printed + 1 s).
  ASSERT_EQ(clock_.size(), 2u) << "the reference lists Sunrise and Sunset";
  ASSERT_TRUE(times_.sunrise_h && times_.sunset_h);
  for (const auto& [name, printed] : clock_) {
    const double ours_s = 3600.0 * (name == "Sunrise" ? *times_.sunrise_h : *times_.sunset_h);
    EXPECT_GE(ours_s, printed - 1e-6) << name;
    EXPECT_LT(ours_s, printed + 1.0) << name;
  }
  EXPECT_FALSE(times_.polarDay);
  EXPECT_FALSE(times_.polarNight);
}

}  // namespace
}  // namespace facelight::geo
