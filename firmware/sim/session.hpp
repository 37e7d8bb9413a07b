#pragma once
// facelight-sim session: writes a simulated field session — recording + truth — into a folder (docs/field-session.md).
//
// What is simulated, per stream (the plan, session_plan.hpp, gives the motion, the head and the weather):
//   IMU    the ICM-20948 register-level simulator (drivers/imu) driven by the plan's motion with a sensor error model
//          (gyro bias, noise, a little hard iron), read by the real driver through the simulated I2C bus at the
//          board's rate, from 2 s before the first frame (the AHRS aligns before the cameras start).
//   front  640x480 at 30 fps, colour MJPEG as a UVC webcam gives (sRGB-like gamma 2.2): one subject's own face (its
//          photometric-stereo normals, albedo and depth: facelight_synth's face_render; a skin tint on the albedo) at
//          the plan's head pose, lit per channel by the true sun turned into the camera (its colour through the
//          atmosphere; attached and cast shadows), the Preetham or CIE-overcast sky with the ground it lights (SH,
//          bands 0..2), the 3000-K lamp; over the sky and ground behind the user; auto exposure (the recorded
//          exposure time and gain change), grey-world auto white balance (the recorded temperature), sensor noise,
//          motion blur from the device's rotation during the exposure.
//   back   640x360 at 30 fps, MJPEG: the ground at the trench with the marker, stones and their shadows and a real
//          18 % grey card, ray cast by facelight_synth's ground_render (independent of the unit's GLES renderer) from
//          the device's true pose, lit by the same sun, sky and lamp; auto exposure through its own photometry
//          (f/2.2, C = 1.0 cd·s/m²; white balance fixed at unity), noise, blur as the front. The virtual grey card
//          the unit draws beside the real one is baked and written with its placement (grey_card.flprt, .toml).
// Deterministic: every frame is a pure function of the options and its index (noise seeded per frame); frames are
// rendered on N threads in chunks and written in stamp order, so the bytes do not depend on N.
#include <cstdint>
#include <string>

#include "session_plan.hpp"

namespace facelight::sim {

struct GenerateOptions {
  SessionOptions plan;
  std::string out;               ///< the session folder (created)
  std::string data;              ///< Yale-B-style folder with the subject (and the others the face model is built from)
  std::string subject;           ///< the face in the front camera
  std::string board;             ///< the board file whose mounts and IMU the session has
  std::string shippedFaceModel;  ///< used when the subject is not in it
  std::string cache;             ///< face models built without the subject are kept here
  int threads = 0;               ///< 0: as many as the machine has cores
  bool force = false;            ///< regenerate even when the folder holds this session already
  /// The skin off the default tint along the melanin axis: ln(R/B) moved by this (0: the default, which is
  /// photometry::SkinColourPrior's mean; the prior's 1-σ is 0.15). To measure what a skin the unit does not expect
  /// does to the light's colour.
  double skinTilt = 0;
};

/// Writes the session; prints progress on stderr. Returns 0, or 1 with a message on stderr.
int generateSession(const GenerateOptions& options);

/// The hash of everything that determines a session's bytes (options, subject, board text, the tool's format
/// version): a folder whose truth.json carries it is up to date.
[[nodiscard]] std::string sessionHash(const GenerateOptions& options, const std::string& boardText);

}  // namespace facelight::sim
