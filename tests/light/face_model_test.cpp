#include "facelight/light/face_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "facelight/light/photometric_stereo.hpp"
#include "synthetic_face.hpp"

namespace facelight::light {
namespace {

TEST(FaceModel, SerialiseRoundTripAndCorruption) {
  FaceModel m = testing::sphereFace(40, 48);
  m.landmarks = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  m.provenance = "test";
  const auto bytes = serializeFaceModel(m);
  auto back = parseFaceModel(bytes);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 40);
  EXPECT_EQ(back->valid, m.valid);
  EXPECT_EQ(back->landmarks.size(), 2u);
  EXPECT_EQ(back->provenance, "test");
  auto flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  auto bad = parseFaceModel(flipped);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("checksum"), std::string::npos);
  auto shortBytes = bytes;
  shortBytes.resize(30);
  EXPECT_FALSE(parseFaceModel(shortBytes).ok());
  auto wrongMagic = bytes;
  wrongMagic[0] = 'X';
  EXPECT_NE(parseFaceModel(wrongMagic).error().message.find("magic"), std::string::npos);
  EXPECT_FALSE(parseFaceModel({}).ok());
}

TEST(FaceModel, IntegratingASpheresNormalsGivesTheSphere) {
  const FaceModel m = testing::sphereFace(60, 60, false);
  const auto z = integrateNormals(m.width, m.height, m.normal, m.valid, 10.0);
  // Compare with the true depth up to the free constant.
  double meanTrue = 0, meanZ = 0;
  int n = 0;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (m.valid[i]) meanTrue += m.depth[i], meanZ += z[i], ++n;
  meanTrue /= n;
  meanZ /= n;
  double worst = 0;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (m.valid[i]) worst = std::max(worst, std::abs((z[i] - meanZ) - (m.depth[i] - meanTrue)));
  EXPECT_LT(worst, 0.6);  // model pixels, over a sphere ~30 px deep
}

TEST(FaceModel, HorizonMapShadowsBehindTheNose) {
  const FaceModel m = testing::sphereFace();
  const HorizonMap h = computeHorizonMap(m, 32, 96);
  // A grazing light from the image's right (+x): the pixel just left of the nose is in its shadow, the pixel on the
  // right of the nose is lit; a frontal light reaches both.
  const Vec3 right = Vec3(1, 0, -0.15).normalized();
  const int cy = 48, cx = 42;
  EXPECT_FALSE(h.visible(m.index(cx - 8, cy), right));
  EXPECT_TRUE(h.visible(m.index(cx + 8, cy), right));
  EXPECT_TRUE(h.visible(m.index(cx - 8, cy), Vec3(0, 0, -1)));
  // Behind the face plane, nothing is lit at the centre.
  EXPECT_FALSE(h.visible(m.index(cx, cy), Vec3(0.3, 0, 1).normalized()));
}

TEST(PhotometricStereo, RecoversNormalsWithShadowsAndSaturation) {
  const FaceModel truth = testing::sphereFace(40, 48, false);
  std::vector<std::vector<std::uint8_t>> imgs;
  std::vector<PhotometricImage> ps;
  for (double az = -60; az <= 60; az += 30)
    for (double el = -30; el <= 45; el += 25) {
      const Vec3 l = cameraFromAzimuthElevation(degToRad(az), degToRad(el));
      imgs.push_back(testing::render(truth, l, 300, 0));  // 300: the brightest pixels saturate at 255
    }
  std::size_t k = 0;
  for (double az = -60; az <= 60; az += 30)
    for (double el = -30; el <= 45; el += 25)
      ps.push_back({imgs[k++].data(), cameraFromAzimuthElevation(degToRad(az), degToRad(el))});
  const auto s = photometricStereo(ps, truth.width, truth.height, nullptr, {});
  double worst = 0;
  int n = 0;
  for (std::size_t i = 0; i < truth.valid.size(); ++i) {
    if (!truth.valid[i] || !s.valid[i] || truth.normal[i].z() > -0.5f) continue;
    worst = std::max(worst, radToDeg(angleBetween(truth.normal[i].cast<double>(), s.normal[i].cast<double>())));
    ++n;
  }
  EXPECT_GT(n, 500);
  EXPECT_LT(worst, 3.0);
}

// One surface turned by known rotations: the alignment must find them (up to the re-centring, which makes their mean
// the identity) and leave every subject's normals on the same field; a single subject is left as it is.
TEST(PhotometricStereo, AligningSubjectsUndoesTheirHeadRotations) {
  const FaceModel base = testing::sphereFace(40, 48);
  const std::vector<double> pitch_deg = {-8, -2, 3, 7};  // mean 0: the re-centring keeps them
  const Vec3 yawAxis = Vec3::UnitY();
  for (const bool pitchOnly : {true, false}) {
    std::vector<SubjectSurface> subjects;
    std::vector<Mat3> truth;
    for (std::size_t k = 0; k < pitch_deg.size(); ++k) {
      Mat3 r = Eigen::AngleAxisd(pitch_deg[k] * kPi / 180, Vec3::UnitX()).toRotationMatrix();
      if (!pitchOnly) r = Eigen::AngleAxisd((k % 2 ? 3.0 : -3.0) * kPi / 180, yawAxis).toRotationMatrix() * r;
      SubjectSurface s;
      s.width = base.width, s.height = base.height, s.valid = base.valid;
      s.albedo.assign(base.albedo.begin(), base.albedo.end());
      for (const auto& n : base.normal) s.normal.push_back((r * n.cast<double>()).cast<float>());
      subjects.push_back(s);
      truth.push_back(r);
    }
    const auto found = alignSubjectRotations(subjects, pitchOnly, 3);
    ASSERT_EQ(found.size(), truth.size());
    // found[k]·truth[k] is one common turn (the gauge the re-centring fixes), near the identity: each subject's own
    // turn undone.
    const Mat3 common = found[0] * truth[0];
    EXPECT_LT(Eigen::AngleAxisd(common).angle() * 180 / kPi, 0.5) << (pitchOnly ? "pitch" : "full");
    for (std::size_t k = 1; k < truth.size(); ++k) {
      const Eigen::AngleAxisd left(found[k] * truth[k] * common.transpose());
      EXPECT_LT(left.angle() * 180 / kPi, 0.05) << (pitchOnly ? "pitch " : "full ") << k;
    }
    for (std::size_t i = 0; i < base.normal.size(); ++i)
      if (base.valid[i]) {
        ASSERT_NEAR((subjects[2].normal[i] - subjects[0].normal[i]).norm(), 0.0, 1e-4) << i;
      }
  }
  // A subject of another size is left alone and does not move the others.
  std::vector<SubjectSurface> mixed(3);
  mixed[0].normal = {Vec3f(0, 0, -1), Vec3f(0.6f, 0, -0.8f)}, mixed[0].valid = {1, 1};
  mixed[1] = mixed[0];
  mixed[2].normal = {Vec3f(0, 1, 0)}, mixed[2].valid = {1};
  const auto kept = alignSubjectRotations(mixed, false, 3);
  EXPECT_TRUE(kept[2].isIdentity());
  EXPECT_EQ(mixed[2].normal[0], Vec3f(0, 1, 0));
  EXPECT_LT((mixed[0].normal[1] - Vec3f(0.6f, 0, -0.8f)).norm(), 1e-5);
  std::vector<SubjectSurface> one(1);
  one[0].normal = {Vec3f(0, 0, -1)}, one[0].valid = {1};
  EXPECT_TRUE(alignSubjectRotations(one, true, 3)[0].isIdentity());
  EXPECT_EQ(one[0].normal[0], Vec3f(0, 0, -1));
}

TEST(FaceModel, ResampleHalvesAndKeepsUnitNormals) {
  const FaceModel m = testing::sphereFace();
  const FaceModel h = resampleFaceModel(m, 0.5);
  EXPECT_EQ(h.width, 42);
  EXPECT_EQ(h.height, 48);
  EXPECT_TRUE(h.validate().ok()) << h.validate().error().message;
}

TEST(FaceModel, ScaledPixelsKeepTheirEdgesNotTheirCentres) {
  // Half resolution: model pixel 0 covers crop pixels 0 and 1, so its centre is crop 0.5; the crop's edge (-0.5) is
  // the model's edge.
  EXPECT_DOUBLE_EQ(fromScaledPixel(0, 0.5), 0.5);
  EXPECT_DOUBLE_EQ(toScaledPixel(0.5, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(toScaledPixel(-0.5, 0.5), -0.5);
  EXPECT_DOUBLE_EQ(toScaledPixel(-0.5, 3.0), -0.5);
  for (double v : {-3.25, 0.0, 17.5, 166.0})
    for (double f : {0.25, 0.5, 1.0, 2.0}) EXPECT_NEAR(fromScaledPixel(toScaledPixel(v, f), f), v, 1e-12);
  // The resampled model's landmarks follow the same rule.
  FaceModel m = testing::sphereFace();
  m.landmarks = {Vec3(10, 20, 4)};
  const FaceModel h = resampleFaceModel(m, 0.5);
  ASSERT_EQ(h.landmarks.size(), 1u);
  EXPECT_DOUBLE_EQ(h.landmarks[0].x(), 4.75);
  EXPECT_DOUBLE_EQ(h.landmarks[0].y(), 9.75);
  EXPECT_DOUBLE_EQ(h.landmarks[0].z(), 2.0);
}

}  // namespace
}  // namespace facelight::light
