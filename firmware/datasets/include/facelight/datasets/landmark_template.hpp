#pragma once
// The 68-point landmark template of the face model, measured: dlib's shape predictor on each subject's frontal-lit
// aligned crop (A+000E+00, or the flash nearest the camera axis), averaged over subjects in the crop frame, lifted to
// 3-D with the model's depth.
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/light/face_model.hpp"

namespace facelight::datasets {

/// The subject's 68 landmarks (crop pixels) on its frontal-lit crop, the box placed where dlib's detector puts it on
/// these crops (kDlibBoxInModel). Errors: no frontal image, unreadable file.
[[nodiscard]] Result<std::vector<Vec2>> subjectLandmarks(const YaleSubject& subject, face::DlibFaceDetector& dlib);

/// Mean of the subjects' landmarks with z from the model's depth, in the crop frame (face::LandmarkTemplate units).
[[nodiscard]] face::LandmarkTemplate landmarkTemplate(const std::vector<std::vector<Vec2>>& perSubject,
                                                      const light::FaceModel& model);

/// The same template in the model's own frame (model pixels), as FaceModel::landmarks stores it.
[[nodiscard]] std::vector<Vec3> templateInModelFrame(const face::LandmarkTemplate& t, const light::FaceModel& model);
[[nodiscard]] face::LandmarkTemplate templateInCropFrame(const std::vector<Vec3>& modelFrame,
                                                         const light::FaceModel& model);

}  // namespace facelight::datasets
