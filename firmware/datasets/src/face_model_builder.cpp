#include "facelight/datasets/face_model_builder.hpp"

#include <algorithm>

#include "facelight/datasets/pgm.hpp"

namespace facelight::datasets {

Result<light::FaceModel> buildFaceModel(const YaleDataset& ds, const std::vector<std::string>& subjects,
                                        const FaceModelBuildSettings& settings, const BuildProgress& progress) {
  std::vector<const YaleSubject*> chosen;
  for (const auto& s : ds.subjects)
    if (subjects.empty() || std::find(subjects.begin(), subjects.end(), s.name) != subjects.end()) chosen.push_back(&s);
  if (chosen.empty()) return makeError("face model: none of the requested subjects is in " + ds.root.string());
  std::vector<light::SubjectSurface> surfaces;
  int width = 0, height = 0;
  std::string names;
  for (std::size_t si = 0; si < chosen.size(); ++si) {
    const auto& subj = *chosen[si];
    std::vector<GrayImage> imgs;
    std::vector<light::PhotometricImage> ps;
    imgs.reserve(subj.images.size());
    for (const auto& yi : subj.images) {
      auto img = readPgm(yi.file);
      if (!img) return img.error();
      if (width == 0) {
        width = img->width;
        height = img->height;
      }
      if (img->width != width || img->height != height)
        return makeError(yi.file.string() + ": size " + std::to_string(img->width) + "x" + std::to_string(img->height) +
                         " differs from the dataset's " + std::to_string(width) + "x" + std::to_string(height));
      imgs.push_back(std::move(*img));
    }
    for (std::size_t k = 0; k < imgs.size(); ++k)
      ps.push_back({imgs[k].pixels.data(), subj.images[k].lightDirection()});
    // The ambient image is used only where it is an aligned crop of the same size (some are 640x480 originals).
    std::optional<GrayImage> ambient;
    if (subj.ambient) {
      auto a = readPgm(*subj.ambient);
      if (a && a->width == width && a->height == height) ambient = std::move(*a);
    }
    surfaces.push_back(
        light::photometricStereo(ps, width, height, ambient ? ambient->pixels.data() : nullptr, settings.stereo));
    names += (names.empty() ? "" : ",") + subj.name;
    if (progress) progress(si + 1, chosen.size());
  }
  light::FaceModel full = light::buildMeanFace(surfaces, settings.mean);
  full.provenance = "facelight-facemodel: robust photometric stereo + mean face over " + std::to_string(chosen.size()) +
                    " subjects (" + names + ") of " + ds.root.filename().string();
  if (settings.scale == 1.0) return full;
  return light::resampleFaceModel(full, settings.scale);
}

}  // namespace facelight::datasets
