#include "card_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facelight/photometry/colour.hpp"

namespace facelight::eval {

using nlohmann::json;

Result<GreyCardSetup> parseGreyCardSetup(const std::string& text, const std::string& name) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return makeError(name + ": not a JSON object");
  return parseGreyCardSetup(j.value("cameras", json()), j.value("grey_cards", json()), name);
}

Result<GreyCardSetup> parseGreyCardSetup(const json& cameras, const json& greyCards, const std::string& name) {
  GreyCardSetup g;
  try {
    if (cameras.is_object() && cameras.contains("back")) {
      const json& b = cameras["back"];
      g.back.width = b.at("width").get<int>();
      g.back.height = b.at("height").get<int>();
      g.back.fx = b.at("fx").get<double>();
      g.back.fy = b.at("fy").get<double>();
      g.back.cx = b.at("cx").get<double>();
      g.back.cy = b.at("cy").get<double>();
      g.gamma = b.value("gamma", 2.2);
      if (!(g.gamma >= 0.5 && g.gamma <= 4)) return makeError(name + ": cameras.back.gamma outside [0.5, 4]");
      if (Status s = g.back.validate(); !s) return makeError(name + ": cameras.back: " + s.error().message);
    }
    if (greyCards.is_null()) return g;
    auto spot = [&](const char* key) -> Result<std::optional<GreyCardSpot>> {
      if (!greyCards.contains(key)) return std::optional<GreyCardSpot>{};
      const json& c = greyCards[key];
      GreyCardSpot s;
      s.centre_m = Vec2(c.at("centre_m").at(0).get<double>(), c.at("centre_m").at(1).get<double>());
      s.size_m = c.at("size_m").get<double>();
      s.yaw = degToRad(c.value("yaw_deg", 0.0));
      if (c.contains("albedo"))
        s.albedo =
            Vec3(c["albedo"].at(0).get<double>(), c["albedo"].at(1).get<double>(), c["albedo"].at(2).get<double>());
      if (!(s.size_m > 0 && s.size_m < 10 && s.centre_m.allFinite()))
        return makeError(name + ": grey_cards." + key + ": size or centre not valid");
      return std::optional<GreyCardSpot>(s);
    };
    auto r = spot("real");
    if (!r) return r.error();
    auto v = spot("virtual");
    if (!v) return v.error();
    g.real = *r;
    g.virtualCard = *v;
  } catch (const json::exception& e) {
    return makeError(name + ": " + e.what());
  }
  if ((g.real || g.virtualCard) && g.back.width <= 0) return makeError(name + ": grey_cards without cameras.back");
  return g;
}

std::optional<std::vector<Vec2>> cardPatch(const GreyCardSpot& card, const Iso3& T_cam_marker,
                                           const tracking::CameraIntrinsics& camera) {
  std::vector<Vec2> poly;
  const double h = 0.25 * card.size_m;  // the inner half: ±¼ of the edge around the centre
  const double c = std::cos(card.yaw), s = std::sin(card.yaw);
  for (const auto& [u, v] : {std::pair{-h, -h}, std::pair{h, -h}, std::pair{h, h}, std::pair{-h, h}}) {
    const Vec3 p_marker(card.centre_m.x() + c * u - s * v, card.centre_m.y() + s * u + c * v, 0);
    const Vec3 p = T_cam_marker * p_marker;
    if (p.z() <= 0.05) return std::nullopt;
    const Vec2 px = camera.project(p);
    if (!(px.x() >= 0 && px.y() >= 0 && px.x() <= camera.width - 1 && px.y() <= camera.height - 1)) return std::nullopt;
    poly.push_back(px);
  }
  return poly;
}

namespace {

// Mean BGR codes of the polygon's pixels, and their count.
std::pair<cv::Scalar, int> patchMean(const cv::Mat& img, const std::vector<Vec2>& poly) {
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  std::vector<cv::Point> pts;
  for (const Vec2& p : poly)
    pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  cv::fillConvexPoly(mask, pts, cv::Scalar(255));
  return {cv::mean(img, mask), cv::countNonZero(mask)};
}

Vec3 linearRgb(const cv::Scalar& bgr, double gamma) {
  return {std::pow(bgr[2] / 255.0, gamma), std::pow(bgr[1] / 255.0, gamma), std::pow(bgr[0] / 255.0, gamma)};
}

double luminance(const Vec3& rgb) { return 0.2126 * rgb.x() + 0.7152 * rgb.y() + 0.0722 * rgb.z(); }

Vec3 labOfLinear(const Vec3& rgb) {
  return photometry::xyzToLab(photometry::linearSrgbToXyzMatrix() * rgb, photometry::d65WhiteXyz());
}

}  // namespace

CardResult measureGreyCards(const SessionTruth& truth, const SessionEvaluation& e, const SessionLog& log,
                            const GreyCardSetup& setup, const std::filesystem::path& drawn, int every) {
  CardResult out;
  out.truthHasCards = setup.real && setup.virtualCard;
  if (!out.truthHasCards) {
    out.note = "the truth has no grey cards (a session made before facelight-sim's format 5)";
    return out;
  }
  std::map<std::size_t, std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(drawn, ec))
    if (entry.is_regular_file() && isImage(entry.path()))
      if (auto n = frameNumber(entry.path())) files.emplace(*n, entry.path());
  if (ec || files.empty()) {
    out.note = "no drawn images in " + drawn.string();
    return out;
  }
  std::map<const LogLine*, std::size_t> index;  // the k-th presented back line is the k-th drawn image
  std::size_t presented = 0;
  for (const LogLine& l : log.lines)
    if (l.stream == Stream::Back && boolOf(l.j, "presented")) index[&l] = presented++;
  std::size_t seen = 0;
  std::vector<double> err, absErr, dE;
  for (std::size_t i = 0; i < e.frames.size(); ++i) {
    const FrameResult& f = e.frames[i];
    const TruthRow& t = *f.truth;
    if (t.stream != Stream::Back || !f.log || !f.markerFound || !t.marker_cam || !t.q_marker_cam) continue;
    if (seen++ % static_cast<std::size_t>(std::max(1, every)) != 0) continue;
    const auto k = index.find(f.log);
    if (k == index.end()) continue;
    const auto file = files.find(k->second);
    if (file == files.end()) continue;
    Iso3 T_marker_cam = Iso3::Identity();
    T_marker_cam.linear() = t.q_marker_cam->toRotationMatrix();
    T_marker_cam.translation() = *t.marker_cam;
    const Iso3 T_cam_marker = T_marker_cam.inverse();
    const auto real = cardPatch(*setup.real, T_cam_marker, setup.back);
    const auto virt = cardPatch(*setup.virtualCard, T_cam_marker, setup.back);
    if (!real || !virt) continue;
    const cv::Mat img = cv::imread(file->second.string(), cv::IMREAD_COLOR);
    if (img.empty() || img.cols != setup.back.width || img.rows != setup.back.height) continue;
    ++out.tried;
    const auto [rm, rn] = patchMean(img, *real);
    const auto [vm, vn] = patchMean(img, *virt);
    if (rn < 30 || vn < 30) continue;
    CardFrame c;
    c.truthIndex = static_cast<std::size_t>(&t - truth.rows.data());
    c.t_s = t.t_s;
    const json* d = member(f.log->j, "display");
    c.cameraDisplay = d && d->is_string() && d->get<std::string>() == "camera";
    c.realPatch_px = *real;
    c.virtualPatch_px = *virt;
    c.realLinear = linearRgb(rm, setup.gamma);
    c.virtualLinear = linearRgb(vm, setup.gamma);
    const double yr = luminance(c.realLinear), yv = luminance(c.virtualLinear);
    if (yr > 0 && yv > 0) c.exposureErr_stops = std::log2(yv / yr);
    c.deltaE = photometry::deltaE2000(labOfLinear(c.realLinear), labOfLinear(c.virtualLinear));
    if (c.cameraDisplay) ++out.cameraDisplayFrames;
    if (std::isfinite(c.exposureErr_stops)) {
      err.push_back(c.exposureErr_stops);
      absErr.push_back(std::abs(c.exposureErr_stops));
    }
    if (std::isfinite(c.deltaE)) dE.push_back(c.deltaE);
    out.frames.push_back(c);
  }
  out.exposureSignedMedian_stops = quantile(err, 0.5);
  out.exposureAbsMedian_stops = quantile(absErr, 0.5);
  out.exposureAbsP90_stops = quantile(absErr, 0.9);
  out.deltaEMedian = quantile(dE, 0.5);
  out.deltaEP90 = quantile(dE, 0.9);
  if (out.frames.empty()) out.note = "no drawn frame showed both cards' inner halves";
  return out;
}

std::string greyCardCsv(const CardResult& r, const SessionTruth& truth) {
  std::string out =
      "t_s,motion,weather,display,real_r,real_g,real_b,virtual_r,virtual_g,virtual_b,exposure_err_stops,deltaE2000\n";
  char b[320];
  for (const CardFrame& c : r.frames) {
    const TruthRow& t = truth.rows[c.truthIndex];
    std::snprintf(b, sizeof b, "%.4f,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.3f\n", c.t_s, t.motion.c_str(),
                  t.weather.c_str(), c.cameraDisplay ? "camera" : "reinhard", c.realLinear.x(), c.realLinear.y(),
                  c.realLinear.z(), c.virtualLinear.x(), c.virtualLinear.y(), c.virtualLinear.z(), c.exposureErr_stops,
                  c.deltaE);
    out += b;
  }
  return out;
}

BackLightResult measureBackLight(const SessionEvaluation& e) {
  BackLightResult r;
  std::vector<double> ratio, ratioAbs, sun, sunAbs, ground, groundAbs;
  for (const FrameResult& f : e.frames) {
    const TruthRow& t = *f.truth;
    if (t.stream != Stream::Back || !f.log || !f.markerFound) continue;
    const double drawnRatio = numberOf(f.log->j, "shadow_ratio");
    if (t.shadow_ratio && std::isfinite(drawnRatio)) {
      ratio.push_back(drawnRatio - *t.shadow_ratio);
      ratioAbs.push_back(std::abs(ratio.back()));
    }
    // The ground renderer's own light where the truth has it (format 5), else the session's sun and sky.
    const std::optional<double> sunTruth = t.ground_sun_lux ? t.ground_sun_lux : t.sun_lux;
    const std::optional<double> skyTruth = t.ground_sky_up_lux ? t.ground_sky_up_lux : t.sky_horizontal_lux;
    const double drawnSun = numberOf(f.log->j, "drawn_sun_lux");
    if (sunTruth && *sunTruth > 0 && drawnSun > 0) {
      sun.push_back(std::log2(drawnSun / *sunTruth));
      sunAbs.push_back(std::abs(sun.back()));
    }
    const double groundLux = numberOf(f.log->j, "ground_lux");
    if (sunTruth && skyTruth && groundLux > 0) {
      const double truthGround = *sunTruth * std::max(0.0, t.sun_enu.z()) + *skyTruth;
      if (truthGround > 0) {
        ground.push_back(std::log2(groundLux / truthGround));
        groundAbs.push_back(std::abs(ground.back()));
      }
    }
  }
  r.n = ratio.size();
  r.shadowRatioSignedMedian = quantile(ratio, 0.5);
  r.shadowRatioAbsMedian = quantile(ratioAbs, 0.5);
  r.shadowRatioAbsP90 = quantile(ratioAbs, 0.9);
  r.sunN = sun.size();
  r.sunLuxSignedMedian_stops = quantile(sun, 0.5);
  r.sunLuxAbsP90_stops = quantile(sunAbs, 0.9);
  r.groundN = ground.size();
  r.groundLuxSignedMedian_stops = quantile(ground, 0.5);
  r.groundLuxAbsP90_stops = quantile(groundAbs, 0.9);
  return r;
}

}  // namespace facelight::eval
