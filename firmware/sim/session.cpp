#include "session.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "facelight/board/board_config.hpp"
#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/drivers/icm20948.hpp"
#include "facelight/drivers/imu_sim.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "facelight/drivers/sim_i2c_bus.hpp"
#include "facelight/geo/solar.hpp"
#include "facelight/motion/synthetic.hpp"
#include "facelight/photometry/colour.hpp"
#include "facelight/render/find_placement.hpp"
#include "facelight/render/procedural.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/sky.hpp"
#include "facelight/render/transfer.hpp"
#include "facelight/synth/face_render.hpp"
#include "facelight/synth/ground_render.hpp"

namespace facelight::sim {
namespace fs = std::filesystem;
using json = nlohmann::json;
namespace {

constexpr int kFormatVersion = 6;  // of the generator's output: part of the session hash
constexpr int kFrontW = 640, kFrontH = 480, kBackW = 640, kBackH = 360;
constexpr double kFrontF = 500, kBackF = 520;                    // pixels: ~65° and ~63° horizontal fields of view
constexpr Duration kBackOffset = std::chrono::milliseconds(11);  // the cameras are not synchronised
constexpr double kGamma = 2.2;
// The front camera's photometry (docs/field-session.md, "Photometry"): a lens at f/2.0 and a sensor whose unity-gain
// full scale is reached by 1.2 cd·s/m² × N²/t (ISO 100 by the ISO 12232 saturation-based speed: C = 78/(0.65·S));
// the skin's luminous albedo is 0.4 at the subject's median albedo (photometry::AlbedoPrior's mean). With the sky's
// radiance in kcd/m² and the sun in klux (render/sky), a face pixel's linear level in channel c of the renderer's
// linear RGB is exactly
//   255 · (ρ·tint_c·E_c/π) · t·g·w_c / (N²·C),   ρ = 0.4 · albedo / median(albedo)
// and a sky pixel's 255 · L_c · t·g·w_c/(N²·C), w = the frame's white-balance gains (red, 1, blue): the recorded
// pixels are the scene's linear RGB through the recorded exposure and white balance.
constexpr double kFrontFNumber = 2.0;
constexpr double kFrontCalibration_cds_m2 = 1.2;
constexpr double kSkinAlbedo = 0.4;
// The skin's colour: its reflectance in the renderer's linear RGB (linear sRGB, Rec. 709 primaries) is albedo · tint,
// the tint of a light-to-medium skin with Rec. 709 luminance 1 (so a face pixel's luminance under a neutral light is
// the grey albedo's). Ratios R:G:B = 1.30 : 0.93 : 0.75, the reflectance of light skin at ~610/550/465 nm (Jacquez et
// al. 1955, approximate).
const Vec3 kSkinTint = [] {
  const Vec3 t(1.30, 0.93, 0.75);
  return Vec3(t / sky::luminanceOf(t));
}();
// A skin off that tint along the melanin axis (GenerateOptions::skinTilt): ln(R/B) moved by `tilt`, luminance 1.
Vec3 skinTintTilted(double tilt) {
  const Vec3 t = kSkinTint.cwiseProduct(Vec3(std::exp(tilt / 2), 1.0, std::exp(-tilt / 2)));
  return t / sky::luminanceOf(t);
}
// The work lamp: a warm white of 3000 K (a blackbody, luminance 1 in linear sRGB) times its illuminance.
constexpr double kLampCct_K = 3000;
// The front camera's auto white balance (grey world): the illuminant's CCT estimated from the frame's mean linear
// RGB, clamped to this range and smoothed in mired.
constexpr double kAwbMin_K = 2500, kAwbMax_K = 10000;
// The back camera's photometry, its own (deliberately not the front's, so a reader that mixes them up is caught): a
// lens at f/2.2 and a sensor whose unity-gain full scale is reached by 1.0 cd·s/m² × N²/t. The ground renderer's
// radiance is in kcd/m² (render/sky's units), so a back pixel's linear level is exactly
//   255 · L · t·g / (N²·C)      per channel of the renderer's linear RGB,
// and its white balance is fixed at unity gains in that RGB (daylight: the renderer's RGB is the light's, no AWB).
constexpr double kBackFNumber = 2.2;
constexpr double kBackCalibration_cds_m2 = 1.0;
// The virtual grey card's bake: what facelightd bakes its site models with (BackPathSettings: band 3, 256 samples,
// shadowed transfer).
constexpr int kCardBakeBand = 3, kCardBakeSamples = 256;
constexpr int kChunk = 24;  // frames rendered at once (memory: ~5 MB a frame pair)

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::uint64_t frameSeed(std::uint64_t seed, int stream, std::int64_t k) {
  return fnv1a(std::to_string(seed) + ":" + std::to_string(stream) + ":" + std::to_string(k));
}

Timestamp frameStamp(Timestamp start, std::int64_t k, double fps) {
  return start + Duration(static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / fps)));
}

std::string hex(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

// ---- the sky, the sun and the lamp at one instant ----------------------------------------------------------------
struct Light {
  sky::Sky sky;
  Vec3 sunEnu{0, 0, 1};
  double sunElevation = 0;
  double sunIlluminance = 0;  ///< klux on a plane facing the sun, before cloud and shade
  bool sunUp = false;
  Vec3 sunRgb = Vec3::Zero();  ///< the same per channel (linear RGB klux, its luminance sunIlluminance)
};

Result<Light> lightAt(const SessionOptions& o, const geo::CivilTime& utc0, double t, double cloud) {
  geo::SpaInput in;
  in.utc = utc0;
  in.utc.second += t;
  // Normalise the civil time's seconds (SPA wants 0 ≤ s < 60 within its minute).
  while (in.utc.second >= 60) {
    in.utc.second -= 60;
    if (++in.utc.minute == 60) {
      in.utc.minute = 0;
      if (++in.utc.hour == 24) in.utc.hour = 0, ++in.utc.day;  // sessions are minutes long: no month roll-over
    }
  }
  in.latitude_deg = o.latitude_deg;
  in.longitude_deg = o.longitude_deg;
  in.elevation_m = o.elevation_m;
  in.deltaT_s = geo::estimateDeltaT_s(utc0.year, utc0.month);
  auto sun = geo::solarPosition(in, geo::SolarAlgorithm::Spa);
  if (!sun) return sun.error();
  sky::SkyParams p;
  p.sunDirection = sun->directionEnu;
  p.turbidity = 3.0;
  p.condition = cloud > 0.5 ? sky::SkyCondition::Overcast : sky::SkyCondition::Clear;
  p.groundAlbedo = 0.2;
  auto s = sky::Sky::create(p);
  if (!s) return s.error();
  Light l{std::move(*s), sun->directionEnu, elevationFromEnu(sun->directionEnu), 0, sun->aboveHorizon};
  l.sunRgb = sky::sunIlluminanceClear(3.0, std::min(sun->zenith, degToRad(90)));
  l.sunIlluminance = sky::luminanceOf(l.sunRgb);
  if (!sun->aboveHorizon) l.sunIlluminance = 0, l.sunRgb = Vec3::Zero();
  return l;
}

// ---- cameras ------------------------------------------------------------------------------------------------------
tracking::CameraIntrinsics intrinsics(int w, int h, double f) {
  tracking::CameraIntrinsics c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

// Auto exposure as a webcam's: the exposure value X (levels per scene unit) moves 35 % of the way (in log) to the one
// that puts the meter at its target each frame (a first-order loop: ~2.3 frames' time constant, a step is 90 % done
// after 5 frames; UVC webcams and libcamera's AGC damp alike); X is split into an exposure time (whole microseconds,
// 0.05 … 16 ms) and an analogue gain (1 … 16). The sensor's sensitivity (levels per scene unit per ms at unity gain)
// is the camera's photometry's: the front's from kFrontFNumber and kFrontCalibration_cds_m2, the back's from
// kBackFNumber and kBackCalibration_cds_m2 (generateSession); a dusk or a night scene is as dark as the exposure
// limits leave it. The front meters the face (face-priority metering: the 90th percentile of its linear luminance
// before the white balance at 140, highlights kept); the back the whole picture (average metering, the mean at 18 %
// grey).
struct AutoExposure {
  double target = 140;  // linear levels of the meter
  double sensitivity = 1;
  double x = 0;
  struct Setting {
    double exposure_ms = 2, gain = 1, x = 0;
  };
  Setting step(double meter) {
    meter = std::max(meter, 1e-9);
    const double want = target / meter;
    if (x <= 0) {
      x = want;
    } else {
      x *= std::pow(want / x, 0.35);
    }
    Setting s;
    // Whole microseconds, as the frame's controls record them (the gain takes up the remainder).
    s.exposure_ms = std::floor(std::clamp(x / sensitivity, 0.05, 16.0) * 1000) / 1000;
    s.gain = std::clamp(x / (sensitivity * s.exposure_ms), 1.0, 16.0);
    s.x = sensitivity * s.exposure_ms * s.gain;
    return s;
  }
};

// Auto white balance as a webcam's grey world: each frame the illuminant is the frame's mean linear RGB (before
// exposure), its CCT (photometry::cctOfCameraRgb_K, clamped to kAwbMin_K … kAwbMax_K; a frame without one keeps the
// previous) followed 35 % of the way per frame in mired (as the AE follows its target), rounded to whole kelvin: the
// frame's recorded white balance, whose gains (photometry::whiteBalanceGainsForCct) the picture is balanced with.
struct AutoWhiteBalance {
  double mired = 0;  // 0: no frame yet
  int step(const Vec3& meanRgb) {
    if (auto c = photometry::cctOfCameraRgb_K(meanRgb, photometry::WhiteBalanceGains{})) {
      const double want = 1e6 / std::clamp(c->cct_K, kAwbMin_K, kAwbMax_K);
      mired = mired > 0 ? mired + 0.35 * (want - mired) : want;
    } else if (mired <= 0) {
      mired = 1e6 / 6500;  // a first frame without colour: daylight
    }
    return static_cast<int>(std::lround(1e6 / mired));
  }
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// A box blur along a line of `length` pixels at `angle` (radians from +x), on a linear image (any channel count).
void lineBlur(cv::Mat& img, double length, double angle) {
  if (!(length > 1.0)) return;
  const int n = std::min(41, static_cast<int>(std::ceil(length)) | 1);
  cv::Mat k = cv::Mat::zeros(n, n, CV_32F);
  const double c = std::cos(angle), s = std::sin(angle), half = (n - 1) / 2.0;
  for (int i = 0; i < 8 * n; ++i) {
    const double t = (i / (8.0 * n - 1) - 0.5) * std::min(length, static_cast<double>(n));
    const int x = static_cast<int>(std::lround(half + t * c)), y = static_cast<int>(std::lround(half + t * s));
    k.at<float>(y, x) += 1.0f;
  }
  k /= cv::sum(k)[0];
  cv::filter2D(img, img, -1, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
}

// The gamma encoding round(255 · (v/255)^(1/γ)) of a linear level v clipped to 0 … 255, as a table: the codes' lower
// edges 255 · ((k − ½)/255)^γ, k = 1 … 255, and for each of 4096 equal bins of 0 … 255 how many edges lie below it;
// the code is that count plus the edges between the bin's start and v (rarely more than one). Exactly the pow's
// rounding (checked on 5·10⁷ levels), at a fraction of its time: the sensor step is most of a frame's.
class GammaTable {
 public:
  GammaTable() {
    for (int k = 1; k <= 255; ++k)
      edges_[static_cast<std::size_t>(k - 1)] = 255.0 * std::pow((k - 0.5) / 255.0, kGamma);
    for (int b = 0; b < kBins; ++b) {
      const double start = b / kScale - 1e-6;  // at or below every v of the bin
      below_[static_cast<std::size_t>(b)] =
          static_cast<std::uint8_t>(std::upper_bound(edges_.begin(), edges_.end(), start) - edges_.begin());
    }
  }
  [[nodiscard]] std::uint8_t encode(double v) const {
    if (!(v > 0)) return 0;
    if (v >= 255) return 255;
    std::size_t code = below_[static_cast<std::size_t>(v * kScale)];
    while (code < edges_.size() && edges_[code] <= v) ++code;
    return static_cast<std::uint8_t>(code);
  }

 private:
  static constexpr int kBins = 4096;
  static constexpr double kScale = kBins / 255.0;
  std::array<double, 255> edges_{};
  std::array<std::uint8_t, kBins> below_{};
};

// Linear levels → the 8-bit value a gamma-encoding camera writes: exposure, read + shot noise, gamma, clipping.
std::uint8_t encodeLevel(double v, double gain, std::normal_distribution<double>& g, std::mt19937_64& rng) {
  static const GammaTable gamma;
  const double var = 1.2 * 1.2 + 0.04 * gain * std::max(0.0, v);
  v += std::sqrt(var) * g(rng);
  return gamma.encode(v);
}

// The frame as a UVC webcam's MJPEG stream delivers it (baseline JPEG, quality 90; libjpeg through OpenCV, which is
// deterministic): ~10x smaller than YUYV, which keeps a 30-s session under 100 MB. Both cameras are colour (B, G, R
// 8-bit as cv::imencode takes it); the daemon decodes them with cv::imdecode.
std::vector<std::uint8_t> encodeMjpeg(const cv::Mat& img8) {
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", img8, out, {cv::IMWRITE_JPEG_QUALITY, 90});
  return out;
}

void parallelFor(int n, int threads, const std::function<void(int)>& f) {
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t)
    pool.emplace_back([&] {
      for (int i; (i = next.fetch_add(1)) < n;) f(i);
    });
  for (auto& th : pool) th.join();
}

// ---- one frame of each camera
// ----------------------------------------------------------------------------------------
struct FrameJob {
  std::int64_t index = 0;
  double t = 0;
  Timestamp stamp;
  PlanState state;
  Vec3 sunEnu{0, 0, 1};
  bool sunVisibleFace = false, sunVisibleGround = false;
  double sunIlluminance = 0;
  Vec3 sunRgb = Vec3::Zero();      // klux per channel (linear RGB), its luminance sunIlluminance
  double sunClearIlluminance = 0;  // klux: the sun's before cloud and shade
  double skyHorizontal = 0;        // klux: the sky's on a horizontal plane
  std::optional<sky::Sky> sky;
  std::optional<Vec3> lampDir_enu;  // from the head
  double lampIlluminance = 0;       // klux at the head
  // back: the light on the ground as the ground renderer has it (its GroundLighting; luminance, klux)
  double groundSun = 0;       // the sun's illuminance on a plane facing it, 0 when it does not reach the ground
  double groundSunCos = 0;    // cos of its zenith angle (sin of the elevation), the sun on the ground plane
  double groundSkyUp = 0;     // E_sky(up): the sky's on the ground plane (synth::skyIrradianceUp)
  double realCardSunlit = 0;  // the share of the real card's 5 x 5 points the sun reaches (V_sun)
  // results
  cv::Mat linear;  // CV_64FC3 (front) or CV_32FC3 (back), B, G, R: scene units before exposure
  double meter = 0;
  AutoExposure::Setting exposure;
  // front: the ambient SH's band-0 coefficient per channel (R, G, B), the frame's mean linear RGB (the AWB's
  // illuminant estimate) and the white balance it was balanced with
  Vec3 ambientL00 = Vec3::Zero();
  Vec3 meanRgb = Vec3::Zero();
  int whiteBalance_K = 0;
  photometry::WhiteBalanceGains wbGains;
  std::vector<std::uint8_t> jpeg;  // the frame as recorded (MJPEG)
};

struct Scene {
  const SessionPlan* plan = nullptr;
  Mat3 R_device_front, R_device_back;
  Vec3 t_device_back;
  synth::TrueFace face;
  std::vector<std::size_t> meterPixels;    // a fixed subsample of the face's measured pixels
  double backgroundScale = 1;              // scene units of a radiance seen directly (see renderFront)
  double lampIntensity = 0;                // klux·m² (scenario lamp)
  Vec3 lampRgb = Vec3::Ones();             // the lamp's colour (linear RGB, luminance 1)
  Vec3 skinTint = kSkinTint;               // the skin's (linear RGB, luminance 1): kSkinTint tilted by skinTilt
  synth::GroundScene ground;               // the marker frame: the tag at its origin, the trench along its +y
  synth::GroundCard virtualCard;           // the spot the unit draws its virtual card at (nothing real there)
  Mat3 R_world_marker = Mat3::Identity();  // the marker lies flat, its +y along the way the person faces at first
  tracking::CameraIntrinsics frontCam, backCam;
};

cv::Vec3d bgr(const Vec3& rgb) { return {rgb.z(), rgb.y(), rgb.x()}; }

// The front camera's linear picture, per channel of the renderer's linear RGB (stored B, G, R as the back's and as
// cv::imencode wants): the sky and the ground behind the head, the face over them. shadeLinear is linear in the light,
// so the face is shaded once per direct light at unit irradiance (with its cast shadows) and once per channel for the
// ambient SH (no lights), and combined per channel: I_c = tint_c · (sun_c · S + lamp_c · P + A_c) (shadeLinear's
// output is ρ·E, the grey albedo in it). The meter reads the luminance of the untinted face, ρ·E_Y: the face's
// luminance under a neutral light, what a grey face's meter read.
void renderFront(const Scene& sc, FrameJob& j) {
  const Mat3 R_world_front = j.state.motion.q_world_device.toRotationMatrix() * sc.R_device_front;
  const Mat3 R_front_world = R_world_front.transpose();
  const sky::Sky& s = *j.sky;
  // The sky and the ground behind the user, on a coarse grid of view directions (it is smooth), bilinear between.
  cv::Mat grid(31, 41, CV_64FC3);
  for (int gy = 0; gy < grid.rows; ++gy)
    for (int gx = 0; gx < grid.cols; ++gx) {
      const Vec3 d((gx * (kFrontW - 1) / 40.0 - sc.frontCam.cx) / kFrontF,
                   (gy * (kFrontH - 1) / 30.0 - sc.frontCam.cy) / kFrontF, 1.0);
      grid.at<cv::Vec3d>(gy, gx) = bgr(sc.backgroundScale * s.radiance((R_world_front * d).normalized()));
    }
  cv::resize(grid, j.linear, cv::Size(kFrontW, kFrontH), 0, 0, cv::INTER_LINEAR);
  // The ambient: the sky's and the ground's radiance in the camera frame, per channel.
  std::array<synth::Lighting, 3> ambient;
  for (int c = 0; c < 3; ++c) {
    ambient[static_cast<std::size_t>(c)].ambient =
        synth::projectRadiance([&](const Vec3& dc) { return s.radiance((R_world_front * dc).normalized())[c]; }, 1200);
    j.ambientL00[c] = ambient[static_cast<std::size_t>(c)].ambient[0];
  }
  std::vector<double> meter;
  if (j.state.faceInView) {
    const Quat& R_cam_head = j.state.R_cam_head;
    // One direct light at unit irradiance, with its cast shadows: ρ · max(n·l, 0) · V.
    const auto unitLight = [&](const Vec3& dirEnu) {
      synth::Lighting L;
      L.lights.push_back({(R_front_world * dirEnu).normalized(), 1.0, 0, 1});
      return synth::shadeLinear(sc.face, L, R_cam_head, true);
    };
    std::vector<double> sunShade, lampShade;
    if (j.sunVisibleFace) sunShade = unitLight(j.sunEnu);
    if (j.lampDir_enu) lampShade = unitLight(*j.lampDir_enu);
    const Vec3 lamp = j.lampIlluminance * sc.lampRgb;
    const std::size_t n = sc.face.normal.size();
    std::array<std::vector<double>, 3> lin;
    for (int c = 0; c < 3; ++c) {
      std::vector<double>& l = lin[static_cast<std::size_t>(c)];
      l = synth::shadeLinear(sc.face, ambient[static_cast<std::size_t>(c)], R_cam_head, false);
      for (std::size_t i = 0; i < n; ++i) {
        if (!sunShade.empty()) l[i] += j.sunRgb[c] * sunShade[i];
        if (!lampShade.empty()) l[i] += lamp[c] * lampShade[i];
      }
    }
    // The meter before the tint: ρ·E in luminance.
    for (std::size_t i : sc.meterPixels) meter.push_back(sky::luminanceOf(Vec3(lin[0][i], lin[1][i], lin[2][i])));
    std::array<std::vector<double>, 3> view;
    for (int c = 0; c < 3; ++c) {
      for (double& v : lin[static_cast<std::size_t>(c)]) v *= sc.skinTint[c];
      view[static_cast<std::size_t>(c)] = synth::viewLinear(sc.face, lin[static_cast<std::size_t>(c)], R_cam_head);
    }
    const int x0 = static_cast<int>(std::lround(kFrontW / 2.0 + j.state.faceOffset_px.x() - sc.face.width / 2.0));
    const int y0 = static_cast<int>(std::lround(kFrontH / 2.0 + j.state.faceOffset_px.y() - sc.face.height / 2.0));
    for (int y = 0; y < sc.face.height; ++y)
      for (int x = 0; x < sc.face.width; ++x) {
        const std::size_t i = sc.face.index(x, y);
        const Vec3 v(view[0][i], view[1][i], view[2][i]);
        const int fx = x0 + x, fy = y0 + y;
        if (v.allFinite() && fx >= 0 && fy >= 0 && fx < kFrontW && fy < kFrontH)
          j.linear.at<cv::Vec3d>(fy, fx) = bgr(v);
      }
  } else {
    for (int y = 0; y < kFrontH; y += 7)
      for (int x = 0; x < kFrontW; x += 7) {
        const cv::Vec3d& p = j.linear.at<cv::Vec3d>(y, x);
        meter.push_back(sky::luminanceOf(Vec3(p[2], p[1], p[0])));
      }
  }
  j.meter = percentile(meter, 0.9);
  const cv::Scalar m = cv::mean(j.linear);
  j.meanRgb = Vec3(m[2], m[1], m[0]);
}

// The blur of a camera rigid on the device turning at ω during its exposure: at the picture's centre a point moves
// f·(−ω_y, ω_x) pixels per second (small-angle), a line that long times the exposure time.
void rotationBlur(cv::Mat& img, const Mat3& R_device_camera, const Vec3& omega_device, double f, double exposure_ms) {
  const Vec3 w = R_device_camera.transpose() * omega_device;
  const Vec2 v(-f * w.y(), f * w.x());
  lineBlur(img, v.norm() * exposure_ms * 1e-3, std::atan2(v.y(), v.x()));
}

// The exposed linear image (any channel count) as the sensor writes it: encodeLevel on every sample in row, column,
// channel order, from the frame's own noise stream; then MJPEG.
std::vector<std::uint8_t> exposeAndEncode(const cv::Mat& exposed, double gain, std::uint64_t noiseSeed) {
  cv::Mat lin;
  exposed.convertTo(lin, CV_MAKETYPE(CV_64F, exposed.channels()));
  std::mt19937_64 rng(noiseSeed);
  std::normal_distribution<double> g(0.0, 1.0);
  cv::Mat out(lin.rows, lin.cols, CV_MAKETYPE(CV_8U, lin.channels()));
  const int n = lin.cols * lin.channels();
  for (int y = 0; y < lin.rows; ++y) {
    const double* in = lin.ptr<double>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int i = 0; i < n; ++i) o[i] = encodeLevel(in[i], gain, g, rng);
  }
  return encodeMjpeg(out);
}

void encodeFront(const Scene& sc, std::uint64_t seed, FrameJob& j) {
  // The exposure and the white balance's gains (red and blue, green unchanged), before noise and gamma.
  cv::Mat img;
  cv::multiply(j.linear, cv::Scalar(j.exposure.x * j.wbGains.blue, j.exposure.x, j.exposure.x * j.wbGains.red), img);
  // Blur from the device shaking against the head during the exposure (the face otherwise moves with the device).
  if (j.state.motionSegment == "shake")
    rotationBlur(img, sc.R_device_front, j.state.motion.omega_device_radps, kFrontF, j.exposure.exposure_ms);
  j.jpeg = exposeAndEncode(img, j.exposure.gain, frameSeed(seed, 0, j.index));
  j.linear.release();
}

Iso3 backCameraInMarker(const Scene& sc, const PlanState& s) {
  Iso3 T_world_device = Iso3::Identity();
  T_world_device.linear() = s.motion.q_world_device.toRotationMatrix();
  T_world_device.translation() = s.position_world;
  Iso3 T_device_back = Iso3::Identity();
  T_device_back.linear() = sc.R_device_back;
  T_device_back.translation() = sc.t_device_back;
  Iso3 T_world_marker = Iso3::Identity();  // the marker at the world's origin, turned about up
  T_world_marker.linear() = sc.R_world_marker;
  return T_world_marker.inverse() * T_world_device * T_device_back;
}

void renderBack(const Scene& sc, FrameJob& j) {
  const Mat3 R_marker_world = sc.R_world_marker.transpose();
  auto lighting = synth::skyLighting(R_marker_world * j.sunEnu, 3.0, j.state.cloud, 0.2);
  if (!lighting) throw std::runtime_error("ground lighting: " + lighting.error().message);
  if (!j.sunVisibleGround) lighting->sunVisible = false;
  if (auto lamp = sc.plan->lampPosition()) {
    lighting->lamp.present = true;
    lighting->lamp.position_m = R_marker_world * *lamp;
    lighting->lamp.intensity = Vec3::Constant(sc.lampIntensity);
  }
  // The truth of the light on the ground, from the same lighting the picture is rendered with.
  j.groundSun = lighting->sunVisible ? sky::luminanceOf(lighting->sunIrradiance) : 0.0;
  j.groundSunCos = std::max(0.0, lighting->sunDirection.z());
  j.groundSkyUp = sky::luminanceOf(synth::skyIrradianceUp(*lighting));
  if (!sc.ground.cards.empty()) {
    const synth::GroundCard& c = sc.ground.cards.front();
    const auto corners = synth::cardCornersInMarker(c);
    int lit = 0;
    for (int a = 0; a < 5; ++a)
      for (int b = 0; b < 5; ++b) {  // 5 x 5 points from 10 % in from the edges
        const double fa = 0.1 + 0.2 * a, fb = 0.1 + 0.2 * b;
        const Vec3 q = corners[0] + fa * (corners[1] - corners[0]) + fb * (corners[3] - corners[0]);
        lit += synth::sunReachesGround(sc.ground, *lighting, q.head<2>()) ? 1 : 0;
      }
    j.realCardSunlit = lit / 25.0;
  }
  auto img = synth::renderGround(sc.ground, *lighting, sc.backCam, backCameraInMarker(sc, j.state));
  if (!img) throw std::runtime_error("ground render: " + img.error().message);
  j.linear = std::move(*img);
  const cv::Scalar m = cv::mean(j.linear);
  j.meter = (0.0722 * m[0] + 0.7152 * m[1] + 0.2126 * m[2]) * 2.8;  // average metering: the mean at 18 % grey
}

void encodeBack(const Scene& sc, std::uint64_t seed, FrameJob& j) {
  cv::Mat img = j.linear * j.exposure.x;
  rotationBlur(img, sc.R_device_back, j.state.motion.omega_device_radps, kBackF, j.exposure.exposure_ms);
  j.jpeg = exposeAndEncode(img, j.exposure.gain, frameSeed(seed, 1, j.index));
  j.linear.release();
}

// ---- truth --------------------------------------------------------------------------------------------------------
std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
std::string vec(const Vec3& v) { return num(v.x()) + "," + num(v.y()) + "," + num(v.z()); }
std::string quat(const Quat& q) { return num(q.w()) + "," + num(q.x()) + "," + num(q.y()) + "," + num(q.z()); }

const char* kTruthColumns =
    "stream,sequence,stamp_ns,t_s,motion,face_in_view,weather,sun_visible,qwd_w,qwd_x,qwd_y,qwd_z,sun_enu_x,"
    "sun_enu_y,sun_enu_z,sun_elevation_deg,sun_azimuth_deg,sun_front_x,sun_front_y,sun_front_z,sun_head_x,sun_head_y,"
    "sun_head_z,lamp_enu_x,lamp_enu_y,lamp_enu_z,lamp_front_x,lamp_front_y,lamp_front_z,qch_w,qch_x,qch_y,qch_z,"
    "marker_cam_x,marker_cam_y,marker_cam_z,qmc_w,qmc_x,qmc_y,qmc_z,sun_lux,sun_clear_lux,sky_horizontal_lux,"
    "exposure_us,analogue_gain,ground_sun_lux,ground_sky_up_lux,real_card_sunlit,shadow_ratio,sun_cct_K,ambient_cct_K,"
    "lamp_cct_K,white_balance_K";

// The CCT of a linear RGB (photometry::cctOfCameraRgb_K at unity gains), empty when it has none.
std::string cctText(const Vec3& rgb) {
  auto c = photometry::cctOfCameraRgb_K(rgb, photometry::WhiteBalanceGains{});
  return c ? num(c->cct_K) : std::string();
}

std::string truthRow(const Scene& sc, const char* stream, const FrameJob& j) {
  const PlanState& s = j.state;
  const Mat3 R_world_device = s.motion.q_world_device.toRotationMatrix();
  const Mat3 R_front_world = (R_world_device * sc.R_device_front).transpose();
  const Vec3 sunFront = R_front_world * j.sunEnu;
  const Vec3 sunHead = s.R_cam_head.conjugate() * sunFront;
  const AzimuthZenith az = azimuthZenithFromEnu(j.sunEnu);
  std::ostringstream r;
  r << stream << ',' << j.index << ',' << j.stamp.sinceEpoch.count() << ',' << num(j.t) << ',' << s.motionSegment << ','
    << (s.faceInView ? 1 : 0) << ',' << s.weather << ','
    << ((std::string(stream) == "front" ? j.sunVisibleFace : j.sunVisibleGround) ? 1 : 0) << ','
    << quat(s.motion.q_world_device) << ',' << vec(j.sunEnu) << ',' << num(radToDeg(elevationFromEnu(j.sunEnu))) << ','
    << num(radToDeg(az.azimuth)) << ',' << vec(sunFront) << ',' << vec(sunHead) << ',';
  if (j.lampDir_enu)
    r << vec(*j.lampDir_enu) << ',' << vec(R_front_world * *j.lampDir_enu) << ',';
  else
    r << ",,,,,,";
  if (s.faceInView)
    r << quat(s.R_cam_head) << ',';
  else
    r << ",,,,";
  const Iso3 T = backCameraInMarker(sc, s);
  // The marker is "in view" when its centre projects inside the back picture in front of the camera.
  const Vec3 m = T.inverse() * Vec3::Zero();
  const bool inView = m.z() > 0.05 && std::abs(kBackF * m.x() / m.z()) < kBackW / 2.0 - 20 &&
                      std::abs(kBackF * m.y() / m.z()) < kBackH / 2.0 - 20;
  if (inView)
    r << vec(T.translation()) << ',' << quat(Quat(T.linear()).normalized());
  else
    r << ",,,,,,";
  // The light in lux (render/sky's sun in klux on a plane facing it, its sky's horizontal illuminance) and the
  // frame's exposure as recorded.
  const bool sunHere = std::string(stream) == "front" ? j.sunVisibleFace : j.sunVisibleGround;
  r << ',' << num(sunHere ? 1000 * j.sunIlluminance : 0.0) << ',' << num(1000 * j.sunClearIlluminance) << ','
    << num(1000 * j.skyHorizontal) << ',' << std::lround(j.exposure.exposure_ms * 1000) << ',' << num(j.exposure.gain);
  // Back rows: the ground's light as the ground renderer lit it, and the shadow ratio of the ground plane
  // E_sky(up) / (E_sun·sin(el)·V + E_sky(up)) (1: no sun on the ground); front rows leave them empty.
  if (std::string(stream) == "back") {
    const double direct = j.groundSun * j.groundSunCos, total = direct + j.groundSkyUp;
    r << ',' << num(1000 * j.groundSun) << ',' << num(1000 * j.groundSkyUp) << ',' << num(j.realCardSunlit) << ','
      << (total > 0 ? num(j.groundSkyUp / total) : std::string());
  } else {
    r << ",,,,";
  }
  // Front rows: the colour of the light on the face — the sun's RGB as it reaches it (empty where it does not), the
  // ambient SH's band-0 RGB (the sky's and the ground's), the lamp's — and the recorded white balance. Back rows:
  // empty (its white balance is fixed at unity gains, not recorded).
  if (std::string(stream) == "front") {
    r << ',' << (j.sunVisibleFace ? cctText(j.sunRgb) : std::string()) << ',' << cctText(j.ambientL00) << ','
      << (j.lampDir_enu ? num(kLampCct_K) : std::string()) << ',' << j.whiteBalance_K;
  } else {
    r << ",,,,";
  }
  return r.str();
}

json matrixJson(const Mat3& m) {
  return json::array({json::array({m(0, 0), m(0, 1), m(0, 2)}), json::array({m(1, 0), m(1, 1), m(1, 2)}),
                      json::array({m(2, 0), m(2, 1), m(2, 2)})});
}
json cameraJson(const tracking::CameraIntrinsics& c, const std::string& calibration) {
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx},
          {"fy", c.fy},       {"cx", c.cx},         {"cy", c.cy},
          {"gamma", kGamma},  {"fourcc", "MJPG"},   {"calibration", calibration}};
}

// The cameras' response in the board key's words ("gamma 2.2").
std::string responseName() {
  char g[32];
  std::snprintf(g, sizeof g, "gamma %.3g", kGamma);
  return g;
}

// A camera with its photometry (the board keys' names: board/README.md): a replay's absolute light needs it.
json photometricCameraJson(const tracking::CameraIntrinsics& c, const std::string& calibration, double fNumber,
                           double calibration_cds_m2) {
  json j = cameraJson(c, calibration);
  j["response"] = responseName();
  j["f_number"] = fNumber;
  j["calibration_cds_m2"] = calibration_cds_m2;
  return j;
}

// The front camera: colour, the skin's tint, auto white balance (its temperature recorded on every frame).
json frontCameraJson(const tracking::CameraIntrinsics& c, const Vec3& skinTint) {
  json j = photometricCameraJson(c, "front_camera.yaml", kFrontFNumber, kFrontCalibration_cds_m2);
  j["colour"] = true;
  j["skin_albedo"] = kSkinAlbedo;
  j["skin_tint"] = {skinTint.x(), skinTint.y(), skinTint.z()};
  j["white_balance"] = "auto (grey world; white_balance_K recorded per frame)";
  return j;
}

// The back camera: colour, its white balance fixed at unity gains in the ground renderer's linear RGB (daylight).
json backCameraJson(const tracking::CameraIntrinsics& c) {
  json j = photometricCameraJson(c, "back_camera.yaml", kBackFNumber, kBackCalibration_cds_m2);
  j["colour"] = true;
  j["white_balance"] = "fixed unity (daylight)";
  return j;
}

// The board file's text with its [cameras.back] photometry set to the simulated back camera's (response, f_number,
// calibration_cds_m2, board/README.md): those keys in that table are replaced, every other line kept as it is; the
// result is parsed back and checked. Errors: no [cameras.back] table, a result that does not parse or says otherwise.
Result<std::string> boardWithBackPhotometry(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const auto trimmed = [](const std::string& l) {
    const auto b = l.find_first_not_of(" \t");
    return b == std::string::npos ? std::string() : l.substr(b);
  };
  const auto isKey = [&](const std::string& l, const char* key) {
    const std::string t = trimmed(l);
    const std::size_t n = std::strlen(key);
    return t.compare(0, n, key) == 0 && t.size() > n && (t[n] == ' ' || t[n] == '\t' || t[n] == '=');
  };
  std::ostringstream out;
  bool found = false, inBack = false;
  for (const std::string& l : lines) {
    const std::string t = trimmed(l);
    if (!t.empty() && t[0] == '[') {
      inBack = t.compare(0, 14, "[cameras.back]") == 0;
      if (inBack) {
        found = true;
        out << l << "\n";
        char b[128];
        std::snprintf(b, sizeof b, "f_number = %.15g\ncalibration_cds_m2 = %.15g\n", kBackFNumber,
                      kBackCalibration_cds_m2);
        out << "response = \"" << responseName() << "\"  # facelight-sim: the simulated back camera's photometry\n"
            << b;
        continue;
      }
    }
    if (inBack && (isKey(l, "response") || isKey(l, "f_number") || isKey(l, "calibration_cds_m2"))) continue;
    out << l << "\n";
  }
  if (!found) return makeError(source + ": no [cameras.back] table for the back camera's photometry");
  auto parsed = board::parseBoardConfig(out.str(), source + " (with the simulated back photometry)");
  if (!parsed) return parsed.error();
  if (parsed->back.fNumber != kBackFNumber || parsed->back.calibration_cds_m2 != kBackCalibration_cds_m2 ||
      parsed->back.response.rfind("gamma ", 0) != 0)
    return makeError(source + ": the back camera's photometry did not read back");
  return out.str();
}

// The virtual grey card as the daemon draws it: mesh::greyCard at the default site's virtual spot, baked as
// facelightd bakes its site models (shadowed transfer, band 3, 256 samples), written as grey_card.flprt with its
// placement grey_card.toml (prt::placementToml) into the session folder.
Status writeVirtualCard(const synth::GroundCard& card, const fs::path& out) {
  mesh::Mesh m = mesh::greyCard(static_cast<float>(card.size_m), 0.004f, static_cast<float>(card.albedo.y()));
  m.albedo = card.albedo.cast<float>();
  prt::BakeSettings b;
  b.kind = prt::TransferKind::Shadowed;
  b.maxBand = kCardBakeBand;
  b.samples = kCardBakeSamples;
  auto t = prt::bakeTransfer(m, b);
  if (!t) return makeError("grey card bake: " + t.error().message);
  const prt::PrtAsset asset{std::move(m), std::move(*t)};
  if (Status s = prt::writeAsset(asset, out / "grey_card.flprt"); !s) return s;
  prt::FindPlacement p;
  p.name = "grey card";
  p.asset = "grey_card.flprt";
  p.translation_m = Vec3(card.centre.x(), card.centre.y(), 0);
  p.rotation = Quat(Eigen::AngleAxisd(card.yaw, Vec3::UnitZ()));
  std::ofstream f(out / "grey_card.toml");
  f << prt::placementToml(p);
  if (!f) return makeError("cannot write grey_card.toml");
  return {};
}

json cardJson(const synth::GroundCard& c, const synth::GroundScene& scene) {
  return {{"centre_m", {c.centre.x(), c.centre.y()}},
          {"size_m", c.size_m},
          {"yaw_deg", radToDeg(c.yaw)},
          {"albedo", {c.albedo.x(), c.albedo.y(), c.albedo.z()}},
          {"openness", synth::groundOpenness(scene, c.centre)}};
}

// OpenCV's calibration YAML (what facelight-calibrate writes and tracking::parseCalibrationYaml reads): the exact
// pinhole the simulator renders with, no distortion.
std::string calibrationYaml(const tracking::CameraIntrinsics& c) {
  char b[1024];
  std::snprintf(b, sizeof b,
                "%%YAML:1.0\n---\n# facelight-sim session: the simulated camera's exact pinhole (no distortion).\n"
                "calibration_time: \"simulated\"\nimage_width: %d\nimage_height: %d\ncamera_matrix: !!opencv-matrix\n"
                "   rows: 3\n   cols: 3\n   dt: d\n   data: [ %.17g, 0., %.17g, 0., %.17g, %.17g, 0., 0., 1. ]\n"
                "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                "   data: [ 0., 0., 0., 0., 0. ]\n",
                c.width, c.height, c.fx, c.cx, c.fy, c.cy);
  return b;
}

Result<std::string> readText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return makeError("cannot open " + path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The face model the session is read with: the shipped one when it does not hold the subject, else one built from
// the data's other subjects (cached by the data's listing and the subject).
Result<std::vector<std::uint8_t>> faceModelFor(const GenerateOptions& o, const datasets::YaleDataset& ds,
                                               std::string& said) {
  if (auto text = readText(o.shippedFaceModel); text) {
    std::vector<std::uint8_t> bytes(text->begin(), text->end());
    auto m = light::parseFaceModel(bytes);
    if (m && m->provenance.find(o.subject) == std::string::npos) {
      said = "the shipped face model (" + o.shippedFaceModel + "): it does not hold " + o.subject;
      return bytes;
    }
  }
  std::vector<std::string> use;
  std::string listing;
  for (const auto& s : ds.subjects)
    if (s.name != o.subject) {
      use.push_back(s.name);
      listing += s.name + ":" + std::to_string(s.images.size()) + ";";
    }
  if (use.empty()) return makeError("no face model: the shipped one holds " + o.subject + " and the data has no other");
  const fs::path cached = fs::path(o.cache) / ("face_model_without_" + o.subject + "_" + hex(fnv1a(listing)) + ".flfm");
  said = "a face model of the data's " + std::to_string(use.size()) + " other subjects (" + cached.string() + ")";
  if (auto text = readText(cached.string()); text) return std::vector<std::uint8_t>(text->begin(), text->end());
  std::fprintf(stderr, "facelight-sim: building a face model without %s (cached in %s)\n", o.subject.c_str(),
               o.cache.c_str());
  datasets::FaceModelBuildSettings settings;
  datasets::ProgressBar bar("face model", use.size());
  auto model = datasets::buildRegisteredFaceModel(
      ds, use, settings, [&](std::size_t d, std::size_t) { bar.update(d); },
      [](const std::string& line) { std::fprintf(stderr, "facelight-sim: %s\n", line.c_str()); });
  bar.finish();
  if (!model) return model.error();
  std::vector<std::uint8_t> bytes = light::serializeFaceModel(*model);
  std::error_code ec;
  fs::create_directories(o.cache, ec);
  const fs::path part = cached.string() + ".part";
  {
    std::ofstream f(part, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!f) return makeError("cannot write " + part.string());
  }
  fs::rename(part, cached, ec);
  if (ec) return makeError("cannot write " + cached.string() + ": " + ec.message());
  return bytes;
}

// What made the session, as the arguments that decide its bytes (not --out, --threads, --cache: the same session
// written elsewhere, or on more threads, is byte for byte the same).
std::string canonicalCommand(const GenerateOptions& o, const geo::CivilTime& utc) {
  std::ostringstream c;
  c.precision(10);
  c << "facelight-sim session --seconds " << o.plan.seconds << " --seed " << o.plan.seed << " --site "
    << o.plan.latitude_deg << "," << o.plan.longitude_deg << "," << o.plan.elevation_m << " --utc "
    << geo::formatIso8601(utc) << " --subject " << o.subject << " --scenario " << scenarioName(o.plan.scenario)
    << " --data " << fs::path(o.data).filename().string() << " --board " << fs::path(o.board).filename().string();
  if (o.skinTilt != 0) c << " --skin-tilt " << o.skinTilt;
  return c.str();
}

}  // namespace

std::string sessionHash(const GenerateOptions& o, const std::string& boardText) {
  std::ostringstream s;
  s.precision(17);
  const SessionOptions& p = o.plan;
  s << kFormatVersion << '|' << p.seconds << '|' << p.seed << '|' << p.latitude_deg << '|' << p.longitude_deg << '|'
    << p.elevation_m << '|' << (p.utc ? geo::formatIso8601(*p.utc) : "default") << '|' << scenarioName(p.scenario)
    << '|' << p.magneticDeclination_deg << '|' << p.fps << '|' << p.imuRate_Hz << '|' << fs::absolute(o.data).string()
    << '|' << o.subject << '|' << boardText;
  if (o.skinTilt != 0) s << "|skin tilt " << o.skinTilt;  // the default's hash stays what it was
  return hex(fnv1a(s.str()));
}

int generateSession(const GenerateOptions& o) {
  auto fail = [](const std::string& m) {
    std::fprintf(stderr, "facelight-sim session: %s\n", m.c_str());
    return 1;
  };
  const auto boardText = readText(o.board);
  if (!boardText) return fail("board file: " + boardText.error().message);
  auto board = board::parseBoardConfig(*boardText, o.board);
  if (!board) return fail(board.error().message);
  if (board->imu.chip != "icm20948")
    return fail("the simulator models the ICM-20948 only (board has " + board->imu.chip + ")");
  const std::string hash = sessionHash(o, *boardText);
  const fs::path out(o.out);
  if (!o.force) {
    std::ifstream t(out / "truth.json");
    json j = json::parse(t, nullptr, false);
    if (!j.is_discarded() && j.value("hash", "") == hash && j.value("complete", false)) {
      std::fprintf(stderr, "facelight-sim session: %s is up to date (hash %s)\n", o.out.c_str(), hash.c_str());
      return 0;
    }
  }
  auto ds = datasets::scanYaleDataset(o.data);
  if (!ds) return fail(ds.error().message);
  const auto subj = std::find_if(ds->subjects.begin(), ds->subjects.end(),
                                 [&](const datasets::YaleSubject& s) { return s.name == o.subject; });
  if (subj == ds->subjects.end()) return fail("no subject " + o.subject + " in " + o.data);
  std::string modelSaid;
  auto modelBytes = faceModelFor(o, *ds, modelSaid);
  if (!modelBytes) return fail(modelBytes.error().message);

  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return fail("cannot create " + o.out + ": " + ec.message());
  for (const char* f : {"session.flrec", "truth.csv", "truth.json", "face_model.flfm", "front_camera.yaml",
                        "back_camera.yaml", "grey_card.flprt", "grey_card.toml"})
    fs::remove(out / f, ec);

  // The subject's own surface: what the front camera sees.
  Scene sc;
  {
    datasets::FaceModelBuildSettings build;
    auto surf = datasets::subjectSurface(*subj, build.stereo);
    if (!surf) return fail(surf.error().message);
    sc.face = synth::trueFaceFromSurface(*surf);
  }
  std::vector<double> albedo;
  for (std::size_t i = 0; i < sc.face.valid.size(); ++i)
    if (sc.face.valid[i]) albedo.push_back(sc.face.albedo[i]);
  for (std::size_t i = 0; i < sc.face.valid.size(); i += 7)
    if (sc.face.valid[i]) sc.meterPixels.push_back(i);
  // A radiance L seen directly reads as a Lambertian surface of the face's median albedo under irradiance π·L/0.4
  // would: the face's albedo is in image levels per unit irradiance, and skin reflects ~0.4.
  sc.backgroundScale = percentile(albedo, 0.5) * kPi / 0.4;
  sc.R_device_front = board->front.T_device_camera.linear();
  sc.R_device_back = board->back.T_device_camera.linear();
  sc.t_device_back = board->back.T_device_camera.translation();
  sc.frontCam = intrinsics(kFrontW, kFrontH, kFrontF);
  sc.skinTint = skinTintTilted(o.skinTilt);
  sc.backCam = intrinsics(kBackW, kBackH, kBackF);
  {
    auto g = synth::defaultSiteScene(o.plan.seed);
    if (!g) return fail(g.error().message);
    sc.ground = std::move(*g);
    sc.virtualCard = synth::defaultVirtualCard();
  }
  auto sessionBoard = boardWithBackPhotometry(*boardText, o.board);
  if (!sessionBoard) return fail(sessionBoard.error().message);

  // The first frame's stamp: a unit that has been up for ~17 minutes (CLOCK_MONOTONIC).
  const Timestamp start{std::chrono::seconds(1000)};
  const geo::CivilTime utc0 = o.plan.utc ? *o.plan.utc : defaultUtc(o.plan.scenario, o.plan.longitude_deg);
  SessionPlan plan(o.plan, start);
  sc.plan = &plan;
  auto light0 = lightAt(o.plan, utc0, 0, 0);
  if (!light0) return fail(light0.error().message);
  {
    // The person faces 50° to the left of the sun's azimuth: the face lit from the front and the side at the start.
    const double sunAz = azimuthZenithFromEnu(light0->sunEnu).azimuth;
    plan.setStartHeading(sunAz - degToRad(50));
    sc.R_world_marker = Eigen::AngleAxisd(-plan.startHeading(), Vec3::UnitZ()).toRotationMatrix();
  }
  double lampIntensity = 0;  // W/sr-like: klux·m²
  if (auto lamp = plan.lampPosition()) {
    const double d = (*lamp - plan.headPosition(plan.at(0.0))).norm();
    lampIntensity = 0.6 * std::max(light0->sunIlluminance, 2.0) * d * d;  // 0.6 of the low sun at the head (≥ 1.2 klux)
  }
  sc.lampIntensity = lampIntensity;
  {
    auto lampRgb = photometry::blackbodyLinearSrgb(kLampCct_K);
    if (!lampRgb) return fail("the lamp's colour: " + lampRgb.error().message);
    sc.lampRgb = *lampRgb;
  }

  // ---- the recording: metadata, then IMU and frames in stamp order --------------------------------------------------
  auto sink = drivers::recording::openFileSink((out / "session.flrec").string());
  if (!sink) return fail(sink.error().message);
  auto writer = drivers::recording::RecordingWriter::create(std::move(*sink));
  if (!writer) return fail(writer.error().message);
  auto& w = **writer;
  const std::string utcText = geo::formatIso8601(utc0);
  json meta{
      {"recorded_by", "facelight-sim session"},
      {"command", canonicalCommand(o, utc0)},
      {"origin", "simulated field session"},
      {"scenario", scenarioName(o.plan.scenario)},
      {"subject", o.subject},
      {"site",
       {{"latitude_deg", o.plan.latitude_deg},
        {"longitude_deg", o.plan.longitude_deg},
        {"elevation_m", o.plan.elevation_m}}},
      {"started", {{"stamp_ns", start.sinceEpoch.count()}, {"utc", utcText}}},
      {"board_file", o.board},
      {"board_toml", *sessionBoard},
      {"cameras", {{"front", frontCameraJson(sc.frontCam, sc.skinTint)}, {"back", backCameraJson(sc.backCam)}}},
      {"marker", {{"family", "tag36h11"}, {"id", sc.ground.tags.at(0).id}, {"size_m", sc.ground.tags.at(0).tagSize_m}}},
      {"face_model", "face_model.flfm"},
      {"face_model_is", modelSaid},
      // The finds the replay draws: the default site model where the daemon puts it, and the virtual grey card at
      // its spot (the TOML resolved against the recording's folder).
      {"finds", {"column_drum", "grey_card.toml"}}};
  if (Status s = w.writeMetadata(meta.dump()); !s) return fail(s.error().message);
  for (const auto& [file, cam] :
       {std::pair{"front_camera.yaml", sc.frontCam}, std::pair{"back_camera.yaml", sc.backCam}}) {
    std::ofstream f(out / file);
    f << calibrationYaml(cam);
    if (!f) return fail(std::string("cannot write ") + file);
  }
  if (Status s = writeVirtualCard(sc.virtualCard, out); !s) return fail(s.error().message);
  {
    std::ofstream f(out / "face_model.flfm", std::ios::binary);
    f.write(reinterpret_cast<const char*>(modelBytes->data()), static_cast<std::streamsize>(modelBytes->size()));
    if (!f) return fail("cannot write face_model.flfm");
  }

  // IMU: the register-level simulator read by the real driver over the simulated bus, from 2 s before the first
  // frame, every sample in memory (225 Hz × 32 s × ~130 B: small).
  std::vector<ImuSample> imu;
  {
    motion::SensorErrorModel errors;
    errors.gyroBias_radps = Vec3(degToRad(0.3), degToRad(-0.2), degToRad(0.25));
    errors.hardIron_uT = Vec3(1.5, -1.0, 0.8);
    errors.seed = o.plan.seed;
    motion::SyntheticSensorScene scene(plan, errors);
    drivers::ManualClock clock(Timestamp{start.sinceEpoch - std::chrono::seconds(2)});
    drivers::SimI2cBus bus(clock);
    const Mat3 axes = board->imu.R_device_chip();
    drivers::SimIcm20948 chip(scene, clock, axes);
    chip.attachTo(bus, static_cast<std::uint16_t>(board->imu.address));
    drivers::Icm20948Config cfg;
    cfg.address = static_cast<std::uint16_t>(board->imu.address);
    cfg.accelRange_g = static_cast<int>(std::lround(board->imu.accelRange_g));
    cfg.gyroRange_dps = static_cast<int>(std::lround(board->imu.gyroRange_dps));
    cfg.sampleRate_Hz = o.plan.imuRate_Hz;
    cfg.axisMap = axes;
    auto dev = drivers::Icm20948::open(bus, clock, cfg);
    if (!dev) return fail("IMU simulator: " + dev.error().message);
    drivers::LiveImuSource src(**dev, clock, std::chrono::microseconds(static_cast<int>(1e6 / o.plan.imuRate_Hz / 8)));
    while (clock.now() < plan.end()) {
      const drivers::ImuRead r = src.next(std::chrono::milliseconds(100));
      if (r.status == drivers::ImuReadStatus::Sample)
        imu.push_back(r.sample);
      else if (r.status == drivers::ImuReadStatus::Fault)
        return fail("IMU simulator: " + r.error.message);
    }
  }

  const auto frames = static_cast<std::int64_t>(std::floor(o.plan.seconds * o.plan.fps + 1e-9));
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::ofstream truth(out / "truth.csv");
  truth << "# facelight-session-truth 1\n" << kTruthColumns << "\n";
  AutoExposure frontAe, backAe;
  AutoWhiteBalance frontAwb;
  // The front's is its photometry's: a face pixel of albedo a under E klux reads a·E·x levels (the face renderer's
  // units), which must be 255·(0.4·a/median)·1000·E/π · t·g/(N²·C): per ms at unity gain, x = that / (a·E·t_ms).
  frontAe.sensitivity =
      255.0 * kSkinAlbedo / (percentile(albedo, 0.5) * kPi * kFrontFNumber * kFrontFNumber * kFrontCalibration_cds_m2);
  // The back's is its photometry's, as the front's: a pixel of radiance L kcd/m² reads L·x levels, which must be
  // 255·1000·L · t·g / (N²·C) with t in seconds: per ms at unity gain, x = 255 / (N²·C).
  backAe.sensitivity = 255.0 / (kBackFNumber * kBackFNumber * kBackCalibration_cds_m2);
  std::size_t nextImu = 0;
  datasets::ProgressBar bar("session frames", static_cast<std::size_t>(frames));
  auto mjpeg = [](int width, int height) {
    drivers::FrameFormat f;
    f.fourcc = drivers::fourcc::kMjpeg;
    f.width = width;
    f.height = height;
    f.planes.push_back({0, static_cast<std::uint32_t>(width * height * 2)});  // sizeimage as a UVC camera declares
    return f;
  };
  const drivers::FrameFormat frontFmt = mjpeg(kFrontW, kFrontH), backFmt = mjpeg(kBackW, kBackH);
  auto writeImuUpTo = [&](Timestamp t) -> Status {
    for (; nextImu < imu.size() && imu[nextImu].stamp <= t; ++nextImu)
      if (Status s = w.writeImu(imu[nextImu]); !s) return s;
    return {};
  };
  for (std::int64_t c0 = 0; c0 < frames; c0 += kChunk) {
    const int n = static_cast<int>(std::min<std::int64_t>(kChunk, frames - c0));
    std::vector<FrameJob> front(static_cast<std::size_t>(n)), back(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      for (int which = 0; which < 2; ++which) {
        FrameJob& j = which == 0 ? front[static_cast<std::size_t>(i)] : back[static_cast<std::size_t>(i)];
        j.index = c0 + i;
        j.stamp = frameStamp(start, j.index, o.plan.fps) + (which == 0 ? Duration(0) : kBackOffset);
        j.t = plan.seconds(j.stamp);
        j.state = plan.at(j.t);
        auto l = lightAt(o.plan, utc0, j.t, j.state.cloud);
        if (!l) return fail(l.error().message);
        j.sunEnu = l->sunEnu;
        j.sunIlluminance = l->sunIlluminance;
        j.sunRgb = l->sunRgb;
        j.sunClearIlluminance = l->sunIlluminance;
        j.skyHorizontal = sky::luminanceOf(l->sky.skyHorizontalIlluminance());
        j.sunVisibleGround = l->sunUp && j.state.cloud < 0.5;
        j.sunVisibleFace = j.sunVisibleGround && !j.state.shaded;
        j.sky = std::move(l->sky);
        if (auto lamp = plan.lampPosition()) {
          const Vec3 d = *lamp - plan.headPosition(j.state);
          j.lampDir_enu = d.normalized();
          j.lampIlluminance = lampIntensity / d.squaredNorm();
        }
      }
    }
    parallelFor(2 * n, threads, [&](int k) {
      if (k < n)
        renderFront(sc, front[static_cast<std::size_t>(k)]);
      else
        renderBack(sc, back[static_cast<std::size_t>(k - n)]);
    });
    for (int i = 0; i < n; ++i) {  // auto exposure and white balance run frame after frame
      FrameJob& f = front[static_cast<std::size_t>(i)];
      f.exposure = frontAe.step(f.meter);
      f.whiteBalance_K = frontAwb.step(f.meanRgb);
      auto gains = photometry::whiteBalanceGainsForCct(f.whiteBalance_K);
      if (!gains) return fail("white balance: " + gains.error().message);
      f.wbGains = *gains;
      back[static_cast<std::size_t>(i)].exposure = backAe.step(back[static_cast<std::size_t>(i)].meter);
    }
    parallelFor(2 * n, threads, [&](int k) {
      if (k < n)
        encodeFront(sc, o.plan.seed, front[static_cast<std::size_t>(k)]);
      else
        encodeBack(sc, o.plan.seed, back[static_cast<std::size_t>(k - n)]);
    });
    for (int i = 0; i < n; ++i)
      for (int which = 0; which < 2; ++which) {
        const FrameJob& j = which == 0 ? front[static_cast<std::size_t>(i)] : back[static_cast<std::size_t>(i)];
        if (Status s = writeImuUpTo(j.stamp); !s) return fail(s.error().message);
        drivers::FrameInfo info;
        info.stream = which == 0 ? "front" : "back";
        info.format = which == 0 ? frontFmt : backFmt;
        info.stamp = j.stamp;
        info.sequence = static_cast<std::uint32_t>(j.index);
        info.controls.exposure_us = static_cast<std::int32_t>(std::lround(j.exposure.exposure_ms * 1000));
        info.controls.analogueGain = j.exposure.gain;
        info.controls.autoExposure = true;
        if (which == 0) {  // the front's auto white balance; the back's is fixed (unity gains), not recorded
          info.controls.whiteBalance_K = j.whiteBalance_K;
          info.controls.autoWhiteBalance = true;
        }
        const drivers::FramePlane plane{j.jpeg.data(), j.jpeg.size(), info.format.planes[0].stride, -1, 0};
        if (Status s = w.writeFrame(info, std::span<const drivers::FramePlane>(&plane, 1)); !s)
          return fail(s.error().message);
        truth << truthRow(sc, info.stream.c_str(), j) << "\n";
      }
    bar.update(static_cast<std::size_t>(c0 + n));
  }
  if (Status s = writeImuUpTo(plan.end()); !s) return fail(s.error().message);
  bar.finish();
  if (Status s = w.sync(); !s) return fail(s.error().message);
  truth.close();
  if (!truth) return fail("cannot write truth.csv");

  json segments = json::array(), weather = json::array(), events = json::array();
  for (const Segment& s : plan.motionSegments())
    segments.push_back({{"name", s.name}, {"start_s", s.start_s}, {"end_s", s.end_s}});
  for (const Segment& s : plan.weatherSegments())
    weather.push_back({{"name", s.name}, {"start_s", s.start_s}, {"end_s", s.end_s}});
  for (const SessionEvent& e : plan.events()) events.push_back({{"event", e.event}, {"t_s", e.t_s}});
  json tj{{"format", "facelight-session-truth 1"},
          {"hash", hash},
          {"complete", true},
          {"command", canonicalCommand(o, utc0)},
          {"scenario", scenarioName(o.plan.scenario)},
          {"seconds", o.plan.seconds},
          {"seed", o.plan.seed},
          {"subject", o.subject},
          {"face_model", modelSaid},
          {"site", meta["site"]},
          {"utc", utcText},
          {"start_stamp_ns", start.sinceEpoch.count()},
          {"start_heading_deg", radToDeg(plan.startHeading())},
          {"magnetic_declination_deg", o.plan.magneticDeclination_deg},
          {"cameras", meta["cameras"]},
          {"mounts",
           {{"front", {{"R", matrixJson(sc.R_device_front)}}},
            {"back",
             {{"R", matrixJson(sc.R_device_back)},
              {"t", {sc.t_device_back.x(), sc.t_device_back.y(), sc.t_device_back.z()}}}}}},
          {"marker", meta["marker"]},
          {"grey_cards",
           {{"real", cardJson(sc.ground.cards.at(0), sc.ground)},
            {"virtual",
             [&] {
               json v = cardJson(sc.virtualCard, sc.ground);
               v["find"] = "grey_card.toml";
               return v;
             }()}}},
          {"R_world_marker", matrixJson(sc.R_world_marker)},
          {"lamp_position_enu", plan.lampPosition()
                                    ? json{plan.lampPosition()->x(), plan.lampPosition()->y(), plan.lampPosition()->z()}
                                    : json()},
          {"segments", segments},
          {"weather", weather},
          {"events", events},
          {"imu_samples", imu.size()},
          {"frames", {{"front", frames}, {"back", frames}}}};
  {
    std::ofstream f(out / "truth.json");
    f << tj.dump(2) << "\n";
    if (!f) return fail("cannot write truth.json");
  }
  std::fprintf(
      stderr,
      "facelight-sim session: %s: %lld + %lld frames, %zu IMU samples, %.1f MB (%s, %s, sun at %.1f° elevation, "
      "%s)\n",
      o.out.c_str(), static_cast<long long>(frames), static_cast<long long>(frames), imu.size(),
      static_cast<double>(w.bytesWritten()) / 1e6, scenarioName(o.plan.scenario), utcText.c_str(),
      radToDeg(light0->sunElevation), o.subject.c_str());
  return 0;
}

}  // namespace facelight::sim
