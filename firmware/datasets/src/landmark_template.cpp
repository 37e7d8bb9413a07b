#include "facelight/datasets/landmark_template.hpp"

#include <algorithm>
#include <cmath>

#include "facelight/datasets/pgm.hpp"

namespace facelight::datasets {

Result<std::vector<Vec2>> subjectLandmarks(const YaleSubject& subject, face::DlibFaceDetector& dlib) {
  const YaleImage* it = mostFrontalLit(subject);
  if (it == nullptr) return makeError(subject.name + ": no flash image to measure its landmarks on");
  auto img = readPgm(it->file);
  if (!img) return img.error();
  auto obs = dlib.fitLandmarks(img->view(), face::kDlibBoxInModel);
  if (!obs) return obs.error();
  if (obs->landmarks.size() != 68) return makeError(it->file.string() + ": the shape predictor gave no 68 points");
  return obs->landmarks;
}

face::LandmarkTemplate landmarkTemplate(const std::vector<std::vector<Vec2>>& perSubject,
                                        const light::FaceModel& model) {
  face::LandmarkTemplate t;
  if (perSubject.empty()) return t;
  for (std::size_t k = 0; k < 68; ++k) {
    Vec2 sum = Vec2::Zero();
    for (const auto& s : perSubject) sum += s[k];
    const Vec2 c = sum / static_cast<double>(perSubject.size());
    // Depth at the nearest valid model pixel (eyes and nostrils are masked out of the model: search outwards).
    const int mx = static_cast<int>(std::lround(light::toScaledPixel(c.x(), model.scale)));
    const int my = static_cast<int>(std::lround(light::toScaledPixel(c.y(), model.scale)));
    double z = 0;
    bool found = false;
    for (int r = 0; r < 12 && !found; ++r)
      for (int dy = -r; dy <= r && !found; ++dy)
        for (int dx = -r; dx <= r && !found; ++dx) {
          const int x = std::clamp(mx + dx, 0, model.width - 1), y = std::clamp(my + dy, 0, model.height - 1);
          if (model.valid[model.index(x, y)]) z = model.depth[model.index(x, y)], found = true;
        }
    t.points.emplace_back(c.x(), c.y(), z / model.scale);
  }
  return t;
}

std::vector<Vec3> templateInModelFrame(const face::LandmarkTemplate& t, const light::FaceModel& m) {
  std::vector<Vec3> out;
  for (const auto& p : t.points)
    out.emplace_back(light::toScaledPixel(p.x(), m.scale), light::toScaledPixel(p.y(), m.scale), p.z() * m.scale);
  return out;
}

face::LandmarkTemplate templateInCropFrame(const std::vector<Vec3>& pts, const light::FaceModel& m) {
  face::LandmarkTemplate t;
  for (const auto& p : pts)
    t.points.emplace_back(light::fromScaledPixel(p.x(), m.scale), light::fromScaledPixel(p.y(), m.scale),
                          p.z() / m.scale);
  return t;
}

}  // namespace facelight::datasets
