#include "facelight/datasets/face_model_builder.hpp"

#include <algorithm>

#include "facelight/datasets/pgm.hpp"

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

light::FaceModel meanFaceModel(const std::vector<light::SubjectSurface>& surfaces,
                               const std::vector<std::string>& names, const std::string& dataset,
                               const FaceModelBuildSettings& settings) {
  light::FaceModel full = light::buildMeanFace(surfaces, settings.mean);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ",") + n;
  full.provenance = "facelight-facemodel: robust photometric stereo + mean face over " + std::to_string(names.size()) +
                    " subjects (" + list + ") of " + dataset;
  if (settings.scale == 1.0) return full;
  return light::resampleFaceModel(full, settings.scale);
}

Result<light::FaceModel> buildFaceModel(const YaleDataset& ds, const std::vector<std::string>& subjects,
                                        const FaceModelBuildSettings& settings, const BuildProgress& progress) {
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
  return meanFaceModel(surfaces, names, ds.root.filename().string(), settings);
}

}  // namespace facelight::datasets
