#pragma once
// The generic face model: a mean face built by photometric stereo over many subjects (firmware/facemodel).
// It lives in the *model frame* — the aligned face crop's pixel grid scaled by `scale`: x right, y down (image axes),
// z away from the camera, into the head; one unit of x, y and depth is one model pixel.
// Stored per pixel: unit normal (pointing out of the face, towards the camera: n_z < 0 for a frontal face),
// relative albedo (median 1 over the valid region), depth (integrated from the normals, model pixels, mean 0),
// and a validity mask. The 68-point landmark template (dlib/iBUG order) lives in the same frame.
//
// The byte format ("FLFM", version 1, little-endian) is documented in docs/face-model.md.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::light {

struct FaceModel {
  int width = 0;  ///< model pixels
  int height = 0;
  double scale = 1;     ///< model pixels per crop pixel (0.5: the model is half the crop's resolution)
  int cropWidth = 168;  ///< the crop frame the model was built in
  int cropHeight = 192;
  std::vector<Vec3f> normal;  ///< width*height, unit; zero where !valid
  std::vector<float> albedo;  ///< relative albedo
  std::vector<float> depth;   ///< model pixels, + into the head
  std::vector<std::uint8_t> valid;
  /// How far the training subjects agree at the pixel, in [0, 1]: their normals' mean resultant length and the
  /// spread of their albedo (eyes, brows, beard and the silhouette vary between people). Estimators weight by it.
  std::vector<float> reliability;
  /// Principal modes of the training subjects' b = ρ·n fields about the mean (PCA; Blanz & Vetter 1999 in spirit):
  /// mode k at pixel i is modes[(k*N + i)*3 + c]; unit-norm modes, modeSigma[k] the subjects' standard deviation
  /// along it. Lets an estimator fit the individual face in front of it instead of the mean one.
  std::vector<float> modes;
  std::vector<float> modeSigma;
  std::vector<Vec3> landmarks;  ///< 68-point template (model frame), may be empty
  std::string provenance;       ///< how it was built (tool, data, subjects, settings)

  [[nodiscard]] std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
  [[nodiscard]] std::size_t validCount() const;
  [[nodiscard]] int modeCount() const { return static_cast<int>(modeSigma.size()); }
  [[nodiscard]] Vec3 mode(int k, std::size_t i) const {
    const float* p = &modes[(static_cast<std::size_t>(k) * normal.size() + i) * 3];
    return {p[0], p[1], p[2]};
  }
  /// Checks sizes, unit normals, finite values.
  [[nodiscard]] Status validate() const;
};

/// A pixel coordinate between an image and the same image resampled by `scale` new pixels per old one (a face crop
/// and its model grid: scale = FaceModel::scale). Pixel coordinates have their origin at the centre of the top-left
/// pixel (conventions.hpp), so the pixels' edges scale, not their centres.
[[nodiscard]] constexpr double toScaledPixel(double v, double scale) { return (v + 0.5) * scale - 0.5; }
[[nodiscard]] constexpr double fromScaledPixel(double v, double scale) { return (v + 0.5) / scale - 0.5; }

[[nodiscard]] std::vector<std::uint8_t> serializeFaceModel(const FaceModel& model);
/// Parses the byte format; errors name the field and byte offset of what is wrong (bad magic, version, truncation,
/// checksum mismatch, non-unit normals).
[[nodiscard]] Result<FaceModel> parseFaceModel(const std::vector<std::uint8_t>& bytes);

/// Bilinear resampling of the model to another scale (e.g. for an image-scale sweep). Validity is the AND of the
/// four neighbours; normals are re-normalised.
[[nodiscard]] FaceModel resampleFaceModel(const FaceModel& model, double newScale);

/// Horizon map for cast shadows (Max 1988, "Horizon mapping: shadows for bump-mapped surfaces"): for each pixel
/// and each of `bins` image-plane azimuths φ_k = 2πk/bins, the largest slope (z_p − z_q)/|q − p| towards the camera
/// of the surface along the ray q = p + t(cos φ, sin φ). A light l is visible from p iff
///   slope(p, φ_l) ≤ −l_z / |(l_x, l_y)|.
struct HorizonMap {
  int width = 0, height = 0, bins = 0;
  std::vector<float> slope;  ///< (y*width + x)*bins + k
  /// Visibility of direction l (camera/model frame, unit) at pixel i, interpolating between azimuth bins.
  [[nodiscard]] bool visible(std::size_t pixel, const Vec3& l) const;
};
[[nodiscard]] HorizonMap computeHorizonMap(const FaceModel& model, int bins, int maxSteps);

}  // namespace facelight::light
