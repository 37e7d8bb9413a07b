#include "facelight/datasets/face_model_builder.hpp"

#include <algorithm>
#include <cstdio>

#include "facelight/datasets/pgm.hpp"
#include "facelight/light/shape_warp.hpp"

namespace facelight::datasets {

Result<light::SubjectSurface> subjectSurface(const YaleSubject& subj,
                                             const light::PhotometricStereoSettings& settings) {
  std::vector<GrayImage> imgs;
  imgs.reserve(subj.images.size());
  int width = 0, height = 0;
  for (const auto& yi : subj.images) {
    auto img = readPgm(yi.file);
    if (!img) return img.error();
    if (width == 0) width = img->width, height = img->height;
    if (img->width != width || img->height != height)
      return makeError(yi.file.string() + ": size " + std::to_string(img->width) + "x" + std::to_string(img->height) +
                       " differs from the subject's " + std::to_string(width) + "x" + std::to_string(height));
    imgs.push_back(std::move(*img));
  }
  if (imgs.empty()) return makeError(subj.name + ": no usable flash images");
  std::vector<light::PhotometricImage> ps;
  for (std::size_t k = 0; k < imgs.size(); ++k) ps.push_back({imgs[k].pixels.data(), subj.images[k].lightDirection()});
  // The ambient image is used only where it is an aligned crop of the same size (some are 640x480 originals).
  std::optional<GrayImage> ambient;
  if (subj.ambient) {
    auto a = readPgm(*subj.ambient);
    if (a && a->width == width && a->height == height) ambient = std::move(*a);
  }
  return light::photometricStereo(ps, width, height, ambient ? ambient->pixels.data() : nullptr, settings);
}

Result<light::FaceModel> meanFaceModel(const std::vector<light::SubjectSurface>& surfaces,
                                       const std::vector<std::string>& names, const std::string& dataset,
                                       const FaceModelBuildSettings& settings, const SubjectLandmarks& landmarks) {
  std::string registration;
  light::FaceModel full;
  if (settings.registerLandmarks && !landmarks.empty()) {
    std::vector<light::SubjectSurface> reg = surfaces;
    std::vector<std::vector<Vec2>> per(surfaces.size());
    int count = 0;
    for (std::size_t s = 0; s < names.size() && s < per.size(); ++s)
      if (const auto it = landmarks.find(names[s]); it != landmarks.end()) per[s] = it->second, ++count;
    if (auto mean = light::registerSubjects(reg, per, settings.registerLambda); !mean) return mean.error();
    if (settings.alignRotation > 0) {
      (void)light::alignSubjectRotations(reg, settings.alignRotation == 1, 3);
      registration = settings.alignRotation == 1 ? ", each subject's normals pitched onto the mean's"
                                                 : ", each subject's normals turned onto the mean's";
    }
    full = light::buildMeanFace(reg, settings.mean);
    char lam[32];
    std::snprintf(lam, sizeof lam, "%g", settings.registerLambda);
    registration = "; " + std::to_string(count) + " of them registered onto their mean 68 landmarks (thin-plate " +
                   "spline, lambda " + lam + ")" + registration;
  } else {
    full = light::buildMeanFace(surfaces, settings.mean);
  }
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ",") + n;
  full.provenance = "facelight-facemodel: robust photometric stereo + mean face over " + std::to_string(names.size()) +
                    " subjects (" + list + ") of " + dataset + registration;
  if (settings.scale == 1.0) return full;
  return light::resampleFaceModel(full, settings.scale);
}

Result<light::FaceModel> buildFaceModel(const YaleDataset& ds, const std::vector<std::string>& subjects,
                                        const FaceModelBuildSettings& settings, const BuildProgress& progress,
                                        const SubjectLandmarks& landmarks) {
  std::vector<const YaleSubject*> chosen;
  for (const auto& s : ds.subjects)
    if (subjects.empty() || std::find(subjects.begin(), subjects.end(), s.name) != subjects.end()) chosen.push_back(&s);
  if (chosen.empty()) return makeError("face model: none of the requested subjects is in " + ds.root.string());
  std::vector<light::SubjectSurface> surfaces;
  std::vector<std::string> names;
  for (std::size_t si = 0; si < chosen.size(); ++si) {
    auto surf = subjectSurface(*chosen[si], settings.stereo);
    if (!surf) return surf.error();
    surfaces.push_back(std::move(*surf));
    names.push_back(chosen[si]->name);
    if (progress) progress(si + 1, chosen.size());
  }
  return meanFaceModel(surfaces, names, ds.root.filename().string(), settings, landmarks);
}

}  // namespace facelight::datasets
