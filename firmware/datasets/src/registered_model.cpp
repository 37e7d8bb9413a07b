#include <algorithm>

#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/landmark_template.hpp"
#include "facelight/face/detector.hpp"

namespace facelight::datasets {

Result<light::FaceModel> buildRegisteredFaceModel(const YaleDataset& ds, const std::vector<std::string>& use,
                                                  const FaceModelBuildSettings& settings, const BuildProgress& progress,
                                                  const std::function<void(const std::string&)>& note) {
  auto say = [&](const std::string& s) {
    if (note) note(s);
  };
  SubjectLandmarks landmarks;
  std::vector<std::vector<Vec2>> per;
  auto lm = face::DlibLandmarkModel::load();
  if (lm) {
    auto dlib = face::DlibFaceDetector::create(*lm);
    if (!dlib) return dlib.error();
    for (const auto& s : ds.subjects) {
      if (std::find(use.begin(), use.end(), s.name) == use.end()) continue;
      if (auto pts = subjectLandmarks(s, **dlib); pts) {
        per.push_back(*pts);
        landmarks[s.name] = *pts;
      } else {
        say("landmarks: " + pts.error().message + " (skipped)");
      }
    }
  } else {
    say("no landmark template and no registration: " + lm.error().message);
  }
  if (settings.registerLandmarks && landmarks.empty() && lm)
    return makeError("no subject's landmarks were found: cannot register (--no-register)");
  auto model = buildFaceModel(ds, use, settings, progress, landmarks);
  if (!model) return model.error();
  if (!per.empty()) {
    model->landmarks = templateInModelFrame(landmarkTemplate(per, *model), *model);
    model->provenance +=
        "; landmark template from dlib's 68-point predictor on " + std::to_string(per.size()) + " frontal-lit crops";
  }
  return model;
}

}  // namespace facelight::datasets
