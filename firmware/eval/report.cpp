#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "facelight/face/pose.hpp"

namespace facelight::eval {
namespace {

/// The detected images of `detect` and the same images of `crop` (--align detect against crop alignment).
std::pair<std::vector<ImageResult>, std::vector<ImageResult>> detectedPairs(const ConfigResult& detect,
                                                                            const ConfigResult& crop) {
  std::vector<ImageResult> a, b;
  for (std::size_t i = 0; i < detect.images.size() && i < crop.images.size(); ++i)
    if (detect.images[i].detected) a.push_back(detect.images[i]), b.push_back(crop.images[i]);
  return {a, b};
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// p-quantile of `v` (sorted in place), linear between ranks; 0 for an empty vector.
double quantile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string label(const ConfigResult& r) {
  return r.config.name + (r.config.knobs == "default" ? "" : " [" + r.config.knobs + "]");
}

}  // namespace

std::string markdownTables(const std::vector<ConfigResult>& results) {
  std::string md =
      "### Angular error (degrees; a failure counts as 180°)\n\n"
      "| estimator | n | failures | median | mean | p90 | ms/frame |\n|---|---|---|---|---|---|---|\n";
  for (const auto& r : results) {
    const Summary s = summarise(r.images);
    md += "| " + label(r) + " | " + std::to_string(s.n) + " | " + std::to_string(s.failures) + " | " +
          fmt("%.2f", s.median) + " | " + fmt("%.2f", s.mean) + " | " + fmt("%.2f", s.p90) + " | " +
          fmt("%.3f", s.msPerFrame) + " |\n";
  }
  // Why images failed, most frequent first (a failure is never dropped: it is counted above as 180°).
  std::string why;
  for (const auto& r : results) {
    std::map<std::string, std::size_t> count;
    for (const auto& i : r.images)
      if (i.failed) ++count[i.failure.empty() ? "(no reason given)" : i.failure];
    std::vector<std::pair<std::size_t, std::string>> ranked;
    for (const auto& [reason, n] : count) ranked.emplace_back(n, reason);
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t k = 0; k < ranked.size() && k < 5; ++k)
      why += "| " + label(r) + " | " + std::to_string(ranked[k].first) + " | " + ranked[k].second + " |\n";
    if (ranked.size() > 5) why += "| " + label(r) + " | " + std::to_string(ranked.size() - 5) + " more reasons | |\n";
  }
  if (!why.empty()) md += "\n### Failures by reason\n\n| estimator | images | reason |\n|---|---|---|\n" + why;
  md += "\n### Median / p90 error by angle between the light and the camera axis\n\n| estimator |";
  for (const auto& [lo, hi] : kOffAxisBins)
    md += " " + fmt("%.0f", lo) + (hi > 180 ? "°+" : "–" + fmt("%.0f", hi) + "°") + " |";
  md += "\n|---|";
  for (std::size_t i = 0; i < kOffAxisBins.size(); ++i) md += "---|";
  md += "\n";
  for (const auto& r : results) {
    md += "| " + label(r) + " |";
    for (const auto& [lo, hi] : kOffAxisBins) {
      const Summary s = summarise(r.images, lo, hi);
      md += " " + fmt("%.1f", s.median) + " / " + fmt("%.1f", s.p90) + " (n=" + std::to_string(s.n) + ") |";
    }
    md += "\n";
  }
  md += "\n### Milliseconds per frame per stage (mean)\n\n| estimator | stage | ms |\n|---|---|---|\n";
  for (const auto& r : results) {
    std::map<std::string, double> sum;
    for (const auto& i : r.images)
      for (const auto& [k, v] : i.stageMs) sum[k] += v;
    for (const auto& [k, v] : sum)
      md += "| " + label(r) + " | " + k + " | " + fmt("%.4f", v / std::max<std::size_t>(1, r.images.size())) + " |\n";
  }
  return md;
}

std::string alignmentTable(const std::vector<ImageResult>& imgs) {
  // Per detected face: the found similarity against the crop's own (scale 1, roll 0, offset = where it was pasted),
  // and how far the found mapping moves the crop's pixels (centre, and RMS over a 9x9 grid spanning the crop).
  std::vector<double> scale, roll, cx, cy, rms;
  std::map<std::string, std::vector<Vec2>> centreBySubject;
  for (const auto& i : imgs) {
    if (!i.detected || i.cropWidth <= 0) continue;
    const Eigen::Rotation2Dd rot(i.foundRoll);
    auto found = [&](const Vec2& p) -> Vec2 { return i.foundScale * (rot * p) + i.foundOffset; };
    const Vec2 c(0.5 * (i.cropWidth - 1), 0.5 * (i.cropHeight - 1));
    const Vec2 dc = found(c) - (c + i.cropOrigin);
    double sum2 = 0;
    for (int gy = 0; gy < 9; ++gy)
      for (int gx = 0; gx < 9; ++gx) {
        const Vec2 p(gx / 8.0 * (i.cropWidth - 1), gy / 8.0 * (i.cropHeight - 1));
        sum2 += (found(p) - (p + i.cropOrigin)).squaredNorm();
      }
    scale.push_back(100.0 * (i.foundScale - 1.0));
    roll.push_back(radToDeg(i.foundRoll));
    cx.push_back(dc.x());
    cy.push_back(dc.y());
    rms.push_back(std::sqrt(sum2 / 81.0));
    centreBySubject[i.subject].push_back(dc);
  }
  if (rms.empty()) return {};
  auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(std::max<std::size_t>(1, v.size()));
  };
  std::string md =
      "\n### Alignment found vs the crop's own (detected faces; crop frame = scale 1, roll 0, pasted origin)\n\n"
      "| quantity | mean | p10 | median | p90 |\n|---|---|---|---|---|\n";
  auto row = [&](const char* name, std::vector<double> v) {
    const double m = mean(v);
    md += std::string("| ") + name + " | " + fmt("%+.3f", m) + " | " + fmt("%+.3f", quantile(v, 0.1)) + " | " +
          fmt("%+.3f", quantile(v, 0.5)) + " | " + fmt("%+.3f", quantile(v, 0.9)) + " |\n";
  };
  row("scale − 1 (%)", scale);
  row("roll (°)", roll);
  row("crop-centre shift x (px)", cx);
  row("crop-centre shift y (px)", cy);
  row("RMS shift over the crop (px)", rms);
  // Between-subject (the spread of the subjects' mean centre shifts) against within-subject (each subject's shifts
  // about its own mean, i.e. what the light does to the landmarks).
  std::vector<double> between, within;
  for (const auto& [name, v] : centreBySubject) {
    Vec2 m = Vec2::Zero();
    for (const auto& d : v) m += d;
    m /= static_cast<double>(v.size());
    between.push_back(m.norm());
    for (const auto& d : v) within.push_back((d - m).norm());
  }
  md += "\n- centre shift: per-subject mean |shift| median " + fmt("%.2f", quantile(between, 0.5)) + " px (max " +
        fmt("%.2f", quantile(between, 1.0)) + "), within-subject |shift − subject mean| median " +
        fmt("%.2f", quantile(within, 0.5)) + " px, p90 " + fmt("%.2f", quantile(within, 0.9)) + "\n";
  return md;
}

std::string detectionTables(const std::vector<ConfigResult>& detect, const std::vector<ConfigResult>& crop,
                            bool missesReadFrontal) {
  std::string md;
  if (detect.empty()) return md;
  const auto& imgs = detect.front().images;
  std::size_t found = 0;
  double ms = 0;
  std::map<std::string, std::size_t> byStage;
  for (const auto& i : imgs) {
    found += i.detected ? 1 : 0;
    ms += i.detectMs;
    if (i.detected) ++byStage[i.detector];
  }
  md += missesReadFrontal ? "### Landmark pose (a face the detector misses is read frontal, never dropped)\n\n"
                          : "### Detection (a missed face is a failure of every estimator)\n\n";
  md += "- found " + std::to_string(found) + " of " + std::to_string(imgs.size()) + " faces (" +
        fmt("%.1f", 100.0 * found / std::max<std::size_t>(1, imgs.size())) + " %), detection " +
        fmt("%.1f", ms / std::max<std::size_t>(1, imgs.size())) + " ms per frame (mean, all stages tried)\n";
  for (const auto& [k, v] : byStage) md += "- found by stage `" + k + "`: " + std::to_string(v) + "\n";
  md += "\n| off-axis | n | detected |\n|---|---|---|\n";
  for (const auto& [lo, hi] : kOffAxisBins) {
    std::size_t n = 0, d = 0;
    for (const auto& i : imgs)
      if (i.trueOffAxis_deg >= lo && i.trueOffAxis_deg < hi) ++n, d += i.detected ? 1 : 0;
    md += "| " + fmt("%.0f", lo) + "–" + fmt("%.0f", std::min(hi, 180.0)) + "° | " + std::to_string(n) + " | " +
          fmt("%.1f", 100.0 * d / std::max<std::size_t>(1, n)) + " % |\n";
  }
  md += alignmentTable(imgs);
  md +=
      "\n### Error on the detected faces: detect vs crop alignment (same images)\n\n"
      "| estimator | n | median detect | median crop | p90 detect | p90 crop | extra median "
      "|\n|---|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < detect.size() && k < crop.size(); ++k) {
    const auto [a, b] = detectedPairs(detect[k], crop[k]);
    const Summary sa = summarise(a), sb = summarise(b);
    md += "| " + detect[k].config.name + " | " + std::to_string(sa.n) + " | " + fmt("%.2f", sa.median) + " | " +
          fmt("%.2f", sb.median) + " | " + fmt("%.2f", sa.p90) + " | " + fmt("%.2f", sb.p90) + " | " +
          fmt("%+.2f", sa.median - sb.median) + " |\n";
    // Every image, a missed face counted as a 180° failure (never dropped), against crop alignment on them all.
    const Summary fa = summarise(detect[k].images), fb = summarise(crop[k].images);
    md += "| " + detect[k].config.name + " (all, " + std::to_string(fa.failures) + " failures as 180°) | " +
          std::to_string(fa.n) + " | " + fmt("%.2f", fa.median) + " | " + fmt("%.2f", fb.median) + " | " +
          fmt("%.2f", fa.p90) + " | " + fmt("%.2f", fb.p90) + " | " + fmt("%+.2f", fa.median - fb.median) + " |\n";
  }
  return md;
}

std::string sweepCsv(const std::vector<ConfigResult>& results) {
  std::string csv = "estimator,knobs,n,failures,median_deg,mean_deg,p90_deg,ms_per_frame\n";
  for (const auto& r : results) {
    const Summary s = summarise(r.images);
    csv += r.config.name + ",\"" + r.config.knobs + "\"," + std::to_string(s.n) + "," + std::to_string(s.failures) +
           "," + fmt("%.4f", s.median) + "," + fmt("%.4f", s.mean) + "," + fmt("%.4f", s.p90) + "," +
           fmt("%.5f", s.msPerFrame) + "\n";
  }
  return csv;
}

std::string summaryJson(const std::vector<ConfigResult>& defaults, const std::vector<ConfigResult>& crop) {
  nlohmann::json j;
  j["estimators"] = nlohmann::json::array();
  for (std::size_t k = 0; k < defaults.size(); ++k) {
    const ConfigResult& r = defaults[k];
    const Summary s = summarise(r.images);
    nlohmann::json e = {{"name", r.config.name},       {"n", s.n},           {"failures", s.failures},
                        {"median_deg", s.median},      {"mean_deg", s.mean}, {"p90_deg", s.p90},
                        {"ms_per_frame", s.msPerFrame}};
    if (k < crop.size()) {
      const auto [a, b] = detectedPairs(r, crop[k]);
      const Summary sa = summarise(a), sb = summarise(b);
      e["found"] = sa.n;
      e["found_median_deg"] = sa.median;
      e["found_crop_median_deg"] = sb.median;
      e["found_p90_deg"] = sa.p90;
      e["found_crop_p90_deg"] = sb.p90;
    }
    j["estimators"].push_back(e);
  }
  return j.dump(2) + "\n";
}

namespace {
// RFC 4180: a field with a comma, quote or newline is quoted, its quotes doubled.
std::string csvQuoted(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

std::string perImageCsv(const ConfigResult& r) {
  std::string csv =
      "subject,file,true_az_deg,true_el_deg,est_az_deg,est_el_deg,error_deg,failed,ms,detected,found_scale,"
      "found_roll_deg,found_offset_x,found_offset_y,crop_origin_x,crop_origin_y,head_yaw_deg,head_pitch_deg,"
      "read_yaw_deg,read_pitch_deg,intensity,residual_rms,spread_deg,confidence,failure\n";
  for (const auto& i : r.images) {
    const auto t = azimuthElevationFromCamera(i.truth), e = azimuthElevationFromCamera(i.estimate);
    const face::YawPitchRoll ypr = face::yawPitchRoll(i.foundPose), read = face::yawPitchRoll(i.readPose);
    csv += i.subject + "," + i.file + "," + fmt("%.2f", radToDeg(t.azimuth)) + "," +
           fmt("%.2f", radToDeg(t.elevation)) + "," + fmt("%.2f", radToDeg(e.azimuth)) + "," +
           fmt("%.2f", radToDeg(e.elevation)) + "," + fmt("%.3f", i.error_deg) + "," + (i.failed ? "1" : "0") + "," +
           fmt("%.4f", i.ms) + "," + (i.detected ? "1" : "0") + "," + fmt("%.5f", i.foundScale) + "," +
           fmt("%.4f", radToDeg(i.foundRoll)) + "," + fmt("%.3f", i.foundOffset.x()) + "," +
           fmt("%.3f", i.foundOffset.y()) + "," + fmt("%.1f", i.cropOrigin.x()) + "," + fmt("%.1f", i.cropOrigin.y()) +
           "," + fmt("%.2f", radToDeg(ypr.yaw)) + "," + fmt("%.2f", radToDeg(ypr.pitch)) + "," +
           fmt("%.2f", radToDeg(read.yaw)) + "," + fmt("%.2f", radToDeg(read.pitch)) + "," + fmt("%.4f", i.intensity) +
           "," + fmt("%.3f", i.residualRms) + "," + fmt("%.3f", radToDeg(i.spread)) + "," + fmt("%.4f", i.confidence) +
           "," + csvQuoted(i.failure) + "\n";
  }
  return csv;
}

bool writeParetoPlot(const std::vector<ConfigResult>& results, const std::filesystem::path& png) {
  struct P {
    double ms, err;
    std::string name, knobs;
  };
  std::vector<P> pts;
  for (const auto& r : results) {
    const Summary s = summarise(r.images);
    if (s.n > 0 && s.msPerFrame > 0) pts.push_back({s.msPerFrame, s.median, r.config.name, r.config.knobs});
  }
  if (pts.empty()) return false;
  const int W = 1000, H = 640, L = 80, R = 30, T = 40, B = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double xmin = 1e9, xmax = -1e9, ymax = 0;
  for (const auto& p : pts) xmin = std::min(xmin, p.ms), xmax = std::max(xmax, p.ms), ymax = std::max(ymax, p.err);
  xmin = std::log10(xmin) - 0.1;
  xmax = std::log10(xmax) + 0.1;
  ymax = std::max(5.0, ymax * 1.1);
  auto X = [&](double ms) { return L + static_cast<int>((std::log10(ms) - xmin) / (xmax - xmin) * (W - L - R)); };
  auto Y = [&](double e) { return H - B - static_cast<int>(e / ymax * (H - T - B)); };
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(0, 0, 0), 1);
  for (double d = std::ceil(xmin); d <= xmax; d += 1) {
    for (int k = 1; k < 10; ++k) {
      const double v = std::pow(10.0, d) * k;
      if (std::log10(v) < xmin || std::log10(v) > xmax) continue;
      cv::line(img, {X(v), T}, {X(v), H - B}, cv::Scalar(235, 235, 235), 1);
      if (k == 1) cv::putText(img, fmt("%g ms", v), {X(v) - 20, H - B + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
    }
  }
  for (double e = 0; e <= ymax; e += ymax > 40 ? 10 : 5) {
    cv::line(img, {L, Y(e)}, {W - R, Y(e)}, cv::Scalar(235, 235, 235), 1);
    cv::putText(img, fmt("%.0f", e), {L - 35, Y(e) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
  }
  cv::putText(img, "median angular error (deg) vs time per frame (log) - Yale B, leave-subjects-out", {L, T - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0});
  std::map<std::string, cv::Scalar> colour = {
      {"shading", {200, 80, 0}}, {"thesis", {0, 0, 200}}, {"frontal", {120, 120, 120}}};
  // Pareto front over all points: sorted by time, keep those that lower the error.
  std::vector<P> sorted = pts;
  std::sort(sorted.begin(), sorted.end(), [](const P& a, const P& b) { return a.ms < b.ms; });
  std::vector<cv::Point> front;
  double bestErr = 1e9;
  for (const auto& p : sorted)
    if (p.err < bestErr) bestErr = p.err, front.push_back({X(p.ms), Y(p.err)});
  for (std::size_t i = 1; i < front.size(); ++i) cv::line(img, front[i - 1], front[i], cv::Scalar(0, 160, 0), 2);
  for (const auto& p : pts) {
    const auto c = colour.count(p.name) ? colour[p.name] : cv::Scalar(0, 0, 0);
    cv::circle(img, {X(p.ms), Y(p.err)}, 5, c, cv::FILLED);
    cv::putText(img, p.knobs == "default" ? p.name : p.knobs, {X(p.ms) + 7, Y(p.err) - 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.35, c);
  }
  int ly = T + 20;
  for (const auto& [n, c] : colour) {
    cv::circle(img, {W - R - 110, ly - 4}, 5, c, cv::FILLED);
    cv::putText(img, n, {W - R - 100, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.5, c);
    ly += 20;
  }
  cv::putText(img, "green: Pareto front", {W - R - 170, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 160, 0});
  return cv::imwrite(png.string(), img);
}

}  // namespace facelight::eval
