#pragma once
// Robust per-pixel photometric stereo (Woodham 1980) with shadows and saturation excluded, and the mean-face
// construction used by firmware/facemodel.
//   I_k = ρ max(n · l_k, 0) (+ ambient, subtracted beforehand)
// per pixel: least squares for b = ρ n over the samples that are neither dark (attached or cast shadow) nor
// saturated, then re-fits without samples whose predicted shading is ≤ 0 (attached shadow) or whose residual is
// an outlier (cast shadows, specular highlights) by a MAD scale (Hampel's 3σ rule).
#include <cstdint>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/light/face_model.hpp"

namespace facelight::light {

struct PhotometricStereoSettings {
  double darkBelow = 12;     ///< 8-bit levels above ambient: samples at or below are treated as shadowed
  double saturatedAt = 250;  ///< raw 8-bit level at or above which a sample is saturated
  int minSamples = 6;        ///< fewer valid samples → pixel invalid
  int refits = 3;
  double outlierSigmas = 3.0;
  double minConditioning = 0.02;  ///< smallest eigenvalue of LᵀL / N: the lights must span 3-D
};

struct PhotometricImage {
  const std::uint8_t* pixels = nullptr;  ///< width*height, stride == width (the subject's crops share one size)
  Vec3 light;                            ///< unit, towards the flash, camera frame
};

struct SubjectSurface {
  int width = 0, height = 0;
  std::vector<Vec3f> normal;  ///< unit or zero
  std::vector<float> albedo;  ///< |b|, in 8-bit levels per unit irradiance
  std::vector<std::uint8_t> valid;
  std::vector<float> rmsResidual;
};

/// `ambient` may be null (no ambient subtraction); otherwise width*height.
[[nodiscard]] SubjectSurface photometricStereo(const std::vector<PhotometricImage>& images, int width, int height,
                                               const std::uint8_t* ambient, const PhotometricStereoSettings& s);

struct MeanFaceSettings {
  double minValidFraction = 0.5;     ///< of subjects with a valid fit at the pixel
  double minNormalAgreement = 0.85;  ///< mean resultant length of the subjects' unit normals
  double maxGradient = 4.0;  ///< |∂z/∂x|, |∂z/∂y| clamp for integration (grazing normals at the silhouette)
  int modes = 8;             ///< principal modes of the subjects' ρ·n fields kept (≤ subjects − 1)
};

/// Averages subjects (albedo normalised per subject by its median), integrates depth from the mean normals by a
/// least-squares Poisson solve over the valid region (Horn & Brooks 1986; sparse Cholesky), and returns the model in
/// the crop frame at scale 1.
[[nodiscard]] FaceModel buildMeanFace(const std::vector<SubjectSurface>& subjects, const MeanFaceSettings& s);

/// Turns each subject's normals (at fixed pixels, already registered) by the rotation that best aligns them to the
/// subjects' mean normals (Wahba over the pixels where both are valid, every pixel weighted alike; `pitchOnly`: about
/// the x axis only), `iterations` rounds; the rotations are then re-centred so that their chordal mean is the
/// identity (the camera frame of the average subject). Returns each subject's rotation (applied). Subjects whose
/// fields differ in size from the first are not turned (their rotation is the identity, and they do not count).
std::vector<Mat3> alignSubjectRotations(std::vector<SubjectSurface>& subjects, bool pitchOnly, int iterations);

/// Depth from a normal field over a mask (exposed for tests: a sphere's normals must give back the sphere).
[[nodiscard]] std::vector<float> integrateNormals(int width, int height, const std::vector<Vec3f>& normal,
                                                  const std::vector<std::uint8_t>& valid, double maxGradient);

}  // namespace facelight::light
