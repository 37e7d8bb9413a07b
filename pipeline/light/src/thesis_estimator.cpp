#include "facelight/light/thesis_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "facelight/light/circular.hpp"

namespace facelight::light {
namespace {

struct Vector {
  double azimuth, zenith, weight;
};

// One cluster of intensity vectors → one light (step 7).
DirectionalLight lightFromCluster(const std::vector<Vector>& v, const std::vector<double>& membership) {
  std::vector<double> az, w;
  double zsum = 0, wsum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double wi = v[i].weight * membership[i];
    az.push_back(v[i].azimuth);
    w.push_back(wi);
    zsum += wi * v[i].zenith;
    wsum += wi;
  }
  const CircularSummary cs = circularSummary(az, w);
  const double zenith = wsum > 0 ? zsum / wsum : 0;
  // The zenith is measured from the camera-facing axis; with no defined azimuth the light is on that axis.
  const double phi = cs.meanDefined ? cs.mean : 0.0;
  const double s = std::sin(zenith);
  DirectionalLight l;
  // Back from the camera-facing frame (x right, y up, z towards the camera) to the camera frame.
  l.direction = Vec3(s * std::cos(phi), -s * std::sin(phi), -std::cos(zenith)).normalized();
  l.intensity = wsum;
  l.spread = cs.meanDefined ? std::min(kPi, cs.circularStd * s) : kPi;
  l.confidence = cs.resultant;
  return l;
}

}  // namespace

ThesisEstimator::ThesisEstimator(const FaceModel& model, ThesisSettings settings, Clock clock)
    : model_(model), settings_(settings), clock_(std::move(clock)) {}

LightEstimate ThesisEstimator::estimate(const ImageView& frame, const FaceObservation& face) {
  LightEstimate est;
  StageTimer timer(clock_, est);
  auto lap = [&](const char* stage) { timer.lap(stage); };
  auto samples = prepareStage(frame, face, model_, settings_.prepare, est, timer);
  if (!samples) return est;
  // Steps 1–2: lightness (computed in prepare), bilateral filter.
  cv::Mat L(model_.height, model_.width, CV_8U, samples->lightness.data());
  cv::Mat filtered;
  if (settings_.bilateralDiameter > 0)
    cv::bilateralFilter(L, filtered, settings_.bilateralDiameter, settings_.bilateralSigmaColor,
                        settings_.bilateralSigmaSpace);
  else
    filtered = L;
  lap("bilateral");
  // Step 3: threshold above the face's mean lightness.
  double mean = 0;
  int count = 0;
  for (std::size_t i = 0; i < samples->gray.size(); ++i)
    if (model_.valid[i] && std::isfinite(samples->gray[i])) mean += filtered.data[i], ++count;
  if (count < 50) {
    est.failure = "too few face pixels inside the frame";
    return est;
  }
  mean /= count;
  if (mean < 1.0) {
    est.failure = "the face is black";
    return est;
  }
  // Step 4: reflect the view ray (orthographic: v = +z, camera to face) about the rotated model normal.
  const Mat3 R = face.R_cam_head.normalized().toRotationMatrix();
  const Vec3 view(0, 0, 1);
  std::vector<Vector> vecs;
  for (int y = 0; y < model_.height; y += settings_.stride)
    for (int x = 0; x < model_.width; x += settings_.stride) {
      const auto i = model_.index(x, y);
      if (!model_.valid[i] || !std::isfinite(samples->gray[i])) continue;
      const double level = filtered.data[i];
      if (level <= mean + settings_.thresholdAboveMean) continue;
      const Vec3 n = R * model_.normal[i].cast<double>();
      const Vec3 r = view - 2 * view.dot(n) * n;
      // Camera-facing frame: x right, y up, z towards the camera (Eq. 3.2 with r = 1).
      const Vec3 f(r.x(), -r.y(), -r.z());
      vecs.push_back({std::atan2(f.y(), f.x()), std::acos(std::clamp(f.z(), -1.0, 1.0)), level});
    }
  lap("vectors");
  if (vecs.empty()) {
    // A perfectly even face: the overcast case the thesis mentions ("only a dim ambient light").
    est.valid = true;
    est.overcast = true;
    for (auto& ch : est.ambient.channel) ch[0] = mean / (kPi * 0.28209479177387814);
    return est;
  }
  // Steps 5–6: split clusters while their azimuths spread or their zeniths separate.
  struct Cluster {
    std::vector<std::size_t> members;
  };
  std::vector<Cluster> todo{{}}, done;
  todo[0].members.resize(vecs.size());
  std::iota(todo[0].members.begin(), todo[0].members.end(), std::size_t{0});
  while (!todo.empty()) {
    Cluster c = std::move(todo.back());
    todo.pop_back();
    if (static_cast<int>(done.size() + todo.size()) + 1 >= settings_.maxLights || c.members.size() < 4) {
      done.push_back(std::move(c));
      continue;
    }
    std::vector<double> az, w;
    for (auto i : c.members) az.push_back(vecs[i].azimuth), w.push_back(vecs[i].weight);
    const CircularSummary cs = circularSummary(az, w);
    const bool spread = !cs.meanDefined || cs.circularStd > degToRad(settings_.azimuthStdLimit_deg);
    Eigen::MatrixXd pts;
    if (spread) {
      pts.resize(2, static_cast<Eigen::Index>(c.members.size()));
      for (std::size_t k = 0; k < c.members.size(); ++k)
        pts.col(static_cast<Eigen::Index>(k)) << std::cos(vecs[c.members[k]].azimuth),
            std::sin(vecs[c.members[k]].azimuth);
    } else {
      pts.resize(1, static_cast<Eigen::Index>(c.members.size()));
      for (std::size_t k = 0; k < c.members.size(); ++k)
        pts(0, static_cast<Eigen::Index>(k)) = vecs[c.members[k]].zenith;
    }
    FcmSettings fs = settings_.fcm;
    fs.clusters = 2;
    const FcmResult r = fuzzyCMeans(pts, fs, w);
    if (r.centres.rows() != 2) {
      done.push_back(std::move(c));
      continue;
    }
    if (!spread && std::abs(r.centres(0, 0) - r.centres(1, 0)) <= degToRad(settings_.zenithSplit_deg)) {
      done.push_back(std::move(c));  // one light: tight azimuths, one zenith group
      continue;
    }
    Cluster a, b;
    for (std::size_t k = 0; k < c.members.size(); ++k)
      (r.memberships(0, static_cast<Eigen::Index>(k)) >= 0.5 ? a : b).members.push_back(c.members[k]);
    if (a.members.empty() || b.members.empty()) {
      done.push_back(std::move(c));
      continue;
    }
    if (spread) {
      todo.push_back(std::move(a));
      todo.push_back(std::move(b));
    } else {
      done.push_back(std::move(a));
      done.push_back(std::move(b));
    }
  }
  lap("clustering");
  // Step 7: a light per cluster, strongest first.
  for (const auto& c : done) {
    std::vector<Vector> v;
    for (auto i : c.members) v.push_back(vecs[i]);
    est.lights.push_back(lightFromCluster(v, std::vector<double>(v.size(), 1.0)));
  }
  std::sort(est.lights.begin(), est.lights.end(),
            [](const DirectionalLight& a, const DirectionalLight& b) { return a.intensity > b.intensity; });
  const double total = est.lights.front().intensity;
  for (auto& l : est.lights) l.intensity /= std::max(1e-12, total);
  // The pixels below the threshold give the thesis's "dim ambient light".
  double below = 0;
  int nb = 0;
  for (std::size_t i = 0; i < samples->gray.size(); ++i)
    if (model_.valid[i] && std::isfinite(samples->gray[i]) && filtered.data[i] <= mean) below += filtered.data[i], ++nb;
  for (auto& ch : est.ambient.channel) ch[0] = (nb ? below / nb : 0.0) / (kPi * 0.28209479177387814);
  est.valid = true;
  lap("lights");
  return est;
}

}  // namespace facelight::light
