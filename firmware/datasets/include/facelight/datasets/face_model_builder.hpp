#pragma once
// Builds the generic face model from a dataset laid out like Extended Yale B (known flash directions):
// robust photometric stereo per subject (ambient image subtracted), then the mean face (pipeline/light).
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/light/face_model.hpp"
#include "facelight/light/photometric_stereo.hpp"

namespace facelight::datasets {

struct FaceModelBuildSettings {
  double scale = 0.5;  ///< model pixels per crop pixel
  light::PhotometricStereoSettings stereo;
  light::MeanFaceSettings mean;
  /// Register the subjects onto their mean landmarks before averaging (light::registerSubjects; a sharper mean
  /// face). Measured on yaleb-dev (18 leave-one-out folds, --align crop, shading): see docs/face-model.md.
  bool registerLandmarks = true;
  double registerLambda = 1000;  ///< the spline's smoothing (light::ThinPlateSpline)
  /// Turn each registered subject's normals onto the subjects' mean before averaging (light::alignSubjectRotations;
  /// only with registerLandmarks): 0 off, 1 pitch only (the default: see docs/face-model.md), 2 any rotation.
  int alignRotation = 1;
};

/// Per subject name: its 68 landmarks in crop pixels (subjectLandmarks). Subjects without an entry are averaged
/// unregistered.
using SubjectLandmarks = std::map<std::string, std::vector<Vec2>>;

/// Progress: (subjects done, subjects total).
using BuildProgress = std::function<void(std::size_t, std::size_t)>;

/// Photometric stereo of one subject (all its flash images; its ambient crop subtracted where it has one).
[[nodiscard]] Result<light::SubjectSurface> subjectSurface(const YaleSubject& subject,
                                                           const light::PhotometricStereoSettings& settings);

/// The mean face of already-solved subjects, resampled to `scale`, with its provenance; registered by `landmarks`
/// when settings.registerLandmarks (errors: a landmark set of the wrong size, a singular spline).
[[nodiscard]] Result<light::FaceModel> meanFaceModel(const std::vector<light::SubjectSurface>& surfaces,
                                                     const std::vector<std::string>& names, const std::string& dataset,
                                                     const FaceModelBuildSettings& settings,
                                                     const SubjectLandmarks& landmarks = {});

/// `subjects` are the names to use (empty: all). Errors name the file that could not be read or whose size differs.
[[nodiscard]] Result<light::FaceModel> buildFaceModel(const YaleDataset& ds, const std::vector<std::string>& subjects,
                                                      const FaceModelBuildSettings& settings,
                                                      const BuildProgress& progress = {},
                                                      const SubjectLandmarks& landmarks = {});

/// The model facelight-facemodel ships: dlib's 68 points on each used subject's frontal-lit crop register the
/// subjects onto their mean before averaging and become the model's landmark template (in the model frame). A
/// subject whose landmarks are not found is averaged unregistered and named through `note`; without the landmark
/// model nothing is registered (said through `note`). Errors: no subject's landmarks found while registering, and
/// buildFaceModel's.
[[nodiscard]] Result<light::FaceModel> buildRegisteredFaceModel(const YaleDataset& ds,
                                                                const std::vector<std::string>& subjects,
                                                                const FaceModelBuildSettings& settings,
                                                                const BuildProgress& progress = {},
                                                                const std::function<void(const std::string&)>& note = {});

}  // namespace facelight::datasets
