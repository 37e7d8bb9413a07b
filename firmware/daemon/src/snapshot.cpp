#include "facelight/daemon/snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "facelight/face/image_convert.hpp"
#include "facelight/light/shading_estimator.hpp"

namespace facelight::daemon {

cv::Mat lightSphere(const LightEstimate& e, int diameter_px) {
  if (!e.valid || diameter_px < 8) return {};
  const double A[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};
  cv::Mat_<double> value(diameter_px, diameter_px, 0.0);
  cv::Mat_<std::uint8_t> inside(diameter_px, diameter_px, std::uint8_t{0});
  const double r = diameter_px / 2.0;
  double peak = 0;
  for (int y = 0; y < diameter_px; ++y)
    for (int x = 0; x < diameter_px; ++x) {
      const double u = (x + 0.5 - r) / r, v = (y + 0.5 - r) / r, rr = u * u + v * v;
      if (rr >= 1) continue;
      const Vec3 n(u, v, -std::sqrt(1 - rr));
      double s = 0;
      for (const DirectionalLight& l : e.lights) s += l.intensity * std::max(0.0, n.dot(l.direction));
      double basis[9];
      light::shBasisUpTo2(n, 2, basis);
      for (std::size_t j = 0; j < 9; ++j) {
        const auto& ch = e.ambient.channel;  // luminance: the channels' mean (a gray frame has three equal ones)
        s += A[j] * (ch[0][j] + ch[1][j] + ch[2][j]) / 3 * basis[j];
      }
      value(y, x) = std::max(0.0, s);
      inside(y, x) = 1;
      peak = std::max(peak, value(y, x));
    }
  cv::Mat out(diameter_px, diameter_px, CV_8UC1, cv::Scalar(0));
  const double gain = peak > 0 ? 235.0 / peak : 0.0;
  for (int y = 0; y < diameter_px; ++y)
    for (int x = 0; x < diameter_px; ++x)
      if (inside(y, x)) out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(value(y, x) * gain));
  return out;
}

std::string snapshotCaption(const FrontResult& r) {
  std::string text;
  char buf[160];
  if (!r.faceFound) {
    text = "no face";
  } else if (!r.front.valid) {
    text = "no light: " + r.front.failure;
  } else if (r.front.overcast || r.front.lights.empty()) {
    text = "overcast";
  } else {
    const DirectionalLight& l = r.front.lights.front();
    const AzimuthElevation ae = azimuthElevationFromCamera(l.direction);
    std::snprintf(buf, sizeof buf, "light az %+.1f el %+.1f conf %.2f", radToDeg(ae.azimuth), radToDeg(ae.elevation),
                  l.confidence);
    text = buf;
  }
  if (r.sun) text += std::string(" | sun: ") + geo::sunVerdictName(r.sun->verdict);
  return text;
}

std::string backCaption(const BackResult& r) {
  std::string text;
  if (!r.presented) {
    text = "not shown";
  } else if (r.marker) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "marker %.2f m (%d tags)", r.marker->T_backcam_marker.translation().norm(),
                  static_cast<int>(r.marker->tagsUsed));
    text = buf;
    text += r.sunLit ? (r.ephemeris ? " | sun, ephemeris elevation" : " | sun") : " | overcast";
  } else {
    text = "no marker";
  }
  if (!r.note.empty()) text += ": " + r.note;
  return text;
}

Result<cv::Mat> drawFrontSnapshot(const ImageView& frame, const FrontResult& r) {
  cv::Mat scratch;
  auto gray = face::grayView(frame, scratch);
  if (!gray) return makeError("snapshot: " + gray.error().message);
  cv::Mat out;
  cv::cvtColor(*gray, out, cv::COLOR_GRAY2BGR);
  const double unit = std::max(1.0, std::min(out.cols, out.rows) / 240.0);  // line widths and text follow the size
  const int thick = static_cast<int>(std::lround(unit));
  const cv::Scalar green(60, 220, 60), yellow(0, 230, 255), white(255, 255, 255);
  if (r.face) {
    const Rect& b = r.face->box;
    cv::rectangle(out, cv::Rect2d(b.x, b.y, b.width, b.height), green, thick);
    for (const Vec2& p : r.face->landmarks)
      cv::circle(out, cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))), thick,
                 yellow, cv::FILLED);
  }
  // The lit sphere, top right, with a ring so it reads on any background, and the strongest light's direction as
  // seen from the camera: from the centre towards the light's image-plane component.
  const int d = std::max(8, std::min(out.cols, out.rows) / 4);
  if (cv::Mat sphere = lightSphere(r.front, d); !sphere.empty() && d + 4 <= out.cols && d + 4 <= out.rows) {
    const cv::Rect roi(out.cols - d - 2, 2, d, d);
    cv::Mat sphereBgr;
    cv::cvtColor(sphere, sphereBgr, cv::COLOR_GRAY2BGR);
    cv::Mat disc(d, d, CV_8UC1, cv::Scalar(0));  // the whole ball, its shadowed side black, not see-through
    cv::circle(disc, cv::Point(d / 2, d / 2), d / 2, cv::Scalar(255), cv::FILLED);
    sphereBgr.copyTo(out(roi), disc);
    const cv::Point c(roi.x + d / 2, roi.y + d / 2);
    cv::circle(out, c, d / 2, white, thick);
    if (!r.front.lights.empty() && !r.front.overcast) {
      const Vec3& l = r.front.lights.front().direction;
      const cv::Point tip(c.x + static_cast<int>(std::lround(l.x() * d / 2)),
                          c.y + static_cast<int>(std::lround(l.y() * d / 2)));
      cv::arrowedLine(out, c, tip, yellow, thick, cv::LINE_AA, 0, 0.2);
    }
  }
  const double scale = 0.4 * unit;
  int base = 0;
  const std::string caption = snapshotCaption(r);
  const cv::Size ts = cv::getTextSize(caption, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &base);
  cv::rectangle(out,
                cv::Rect(0, out.rows - ts.height - base - 6, std::min(out.cols, ts.width + 8), ts.height + base + 6),
                cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(out, caption, cv::Point(4, out.rows - base - 3), cv::FONT_HERSHEY_SIMPLEX, scale, white, thick,
              cv::LINE_AA);
  return out;
}

}  // namespace facelight::daemon
