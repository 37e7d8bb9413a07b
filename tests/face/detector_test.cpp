// The detectors, landmarks and tracker on real Yale B crops from ../shared (skipped when absent), and bad inputs.
// The dlib landmark model (~100 MB) is loaded once for the whole binary.
#include "facelight/face/detector.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "facelight/datasets/pgm.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/face/tracker.hpp"

namespace facelight::face {
namespace {

const std::filesystem::path kDev = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data" / "yaleb-dev";

ImageView view(const cv::Mat& m) {
  return ImageView{m.data, m.cols, m.rows, m.step[0], m.channels() == 3 ? PixelFormat::Bgr8 : PixelFormat::Gray8};
}

/// yaleBNN_P00A+000E+00 (frontal light) centred in 640x480 mid-gray; the crop's top-left is at (236, 144).
std::optional<cv::Mat> frontal(const std::string& subject, const std::string& angles = "A+000E+00") {
  auto img = datasets::readPgm(kDev / subject / (subject + "_P00" + angles + ".pgm"));
  if (!img) return std::nullopt;
  const cv::Mat crop(img->height, img->width, CV_8U, img->pixels.data());
  auto padded = padIntoFrame(crop, 640, 480, PadMode::MidGray);
  if (!padded) return std::nullopt;
  return *padded;
}
const Vec2 kCropOrigin(236, 144);

cv::Mat rotated(const cv::Mat& m, double deg) {
  // cv::getRotationMatrix2D turns counter-clockwise on screen for positive angles; our roll is clockwise (y down).
  cv::Mat out;
  cv::warpAffine(m, out, cv::getRotationMatrix2D(cv::Point2f(320, 240), -deg, 1.0), m.size(), cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(128));
  return out;
}

class DlibTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(kDefaultLandmarkModel)) return;
    auto m = DlibLandmarkModel::load();
    if (m) model_ = new std::shared_ptr<const DlibLandmarkModel>(std::move(*m));
  }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  void SetUp() override {
    if (!model_) GTEST_SKIP() << "dlib landmark model absent: " << kDefaultLandmarkModel << " (libdlib-data)";
    if (!std::filesystem::exists(kDev)) GTEST_SKIP() << "shared data absent: " << kDev;
  }
  static std::unique_ptr<DlibFaceDetector> detector(DlibOptions o = {}) {
    auto d = DlibFaceDetector::create(*model_, std::move(o));
    EXPECT_TRUE(d.ok()) << d.error().message;
    return d.ok() ? std::move(*d) : nullptr;
  }
  static std::shared_ptr<const DlibLandmarkModel>* model_;
};
std::shared_ptr<const DlibLandmarkModel>* DlibTest::model_ = nullptr;

TEST(DlibModel, MissingFileIsAClearError) {
  auto m = DlibLandmarkModel::load("/nonexistent/shape.dat");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("/nonexistent/shape.dat"), std::string::npos);
  EXPECT_NE(m.error().message.find("libdlib-data"), std::string::npos);
  auto notModel = DlibLandmarkModel::load(kDefaultFaceCascade);  // an XML file, not a dlib model
  if (std::filesystem::exists(kDefaultFaceCascade)) {
    EXPECT_FALSE(notModel.ok());
  }
  EXPECT_FALSE(DlibFaceDetector::create(nullptr).ok());
}

TEST_F(DlibTest, FindsFrontalFacesAndTheirLandmarks) {
  auto det = detector();
  const std::vector<Vec2> mean = templateXY(genericLandmarkTemplate());
  for (const char* s : {"yaleB01", "yaleB05", "yaleB11"}) {
    auto f = frontal(s);
    ASSERT_TRUE(f) << s;
    auto faces = det->detect(view(*f));
    ASSERT_TRUE(faces.ok()) << faces.error().message;
    ASSERT_EQ(faces->size(), 1u) << s;
    const FaceObservation& face = faces->front();
    ASSERT_EQ(face.landmarks.size(), 68u);
    // The generic template is the mean of these landmarks over 18 subjects: a subject's own lie within a few pixels.
    double sum2 = 0;
    for (std::size_t i = 0; i < 68; ++i) sum2 += (face.landmarks[i] - kCropOrigin - mean[i]).squaredNorm();
    EXPECT_LT(std::sqrt(sum2 / 68), 10.0) << s;
    // The similarity places the crop where it was pasted, at the crop's scale.
    EXPECT_NEAR(face.scale, 1.0, 0.12) << s;
    EXPECT_LT((face.offset - kCropOrigin).norm(), 15.0) << s;
    EXPECT_LT(std::abs(radToDeg(face.roll)), 5.0) << s;
    EXPECT_FALSE(face.poseFromLandmarks);  // no 3-D template given
  }
}

TEST_F(DlibTest, RollAndPoseFollowAnImageRotation) {
  DlibOptions o;
  o.model = genericLandmarkTemplate();
  o.camera = PinholeIntrinsics::fromHorizontalFov(640, 480, degToRad(60));
  auto det = detector(o);
  auto f = frontal("yaleB02");
  ASSERT_TRUE(f);
  auto base = det->detect(view(*f));
  ASSERT_TRUE(base.ok() && base->size() == 1);
  for (double deg : {-20.0, 15.0}) {
    auto faces = det->detect(view(rotated(*f, deg)));
    ASSERT_TRUE(faces.ok()) << faces.error().message;
    ASSERT_EQ(faces->size(), 1u) << deg;
    const FaceObservation& face = faces->front();
    EXPECT_NEAR(radToDeg(face.roll - base->front().roll), deg, 2.0);
    ASSERT_TRUE(face.poseFromLandmarks);
    // An in-plane rotation of the image is a rotation about the camera's z by the same angle (up to the small
    // perspective difference of a face off the optical axis); the PnP pose's relative rotation shows it.
    const Quat rel = face.R_cam_head * base->front().R_cam_head.conjugate();
    const Eigen::AngleAxisd aa(rel);
    EXPECT_NEAR(radToDeg(aa.angle()), std::abs(deg), 3.0);
    EXPECT_GT(std::abs(aa.axis().z()), 0.95);
  }
}

TEST_F(DlibTest, ColourFormatsAndStridesGiveTheSameLandmarks) {
  auto det = detector();
  auto f = frontal("yaleB03");
  ASSERT_TRUE(f);
  cv::Mat bgr;
  cv::cvtColor(*f, bgr, cv::COLOR_GRAY2BGR);
  cv::Mat wide(480, 700, CV_8UC3, cv::Scalar(0, 0, 0));
  bgr.copyTo(wide(cv::Rect(0, 0, 640, 480)));
  const ImageView strided{wide.data, 640, 480, wide.step[0], PixelFormat::Bgr8};  // stride 2100, not 1920
  auto a = det->detect(view(*f));
  auto b = det->detect(strided);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 1u);
  ASSERT_EQ(b->size(), 1u);
  for (std::size_t i = 0; i < 68; ++i) EXPECT_LT((a->front().landmarks[i] - b->front().landmarks[i]).norm(), 1.5);
}

TEST_F(DlibTest, RefinementAndPreprocessingStillFindTheFace) {
  DlibOptions o;
  o.refineLandmarks = true;
  o.preprocess = PreprocessOptions{0.6, false, 2.0, 1.0};
  auto det = detector(o);
  EXPECT_EQ(det->name(), "dlib/gamma0.6+clahe2+refine");
  auto f = frontal("yaleB04");
  ASSERT_TRUE(f);
  auto faces = det->detect(view(*f));
  ASSERT_TRUE(faces.ok());
  ASSERT_EQ(faces->size(), 1u);
  EXPECT_LT((faces->front().offset - kCropOrigin).norm(), 15.0);
}

TEST_F(DlibTest, JitteredBoxesAndAWeightedSimilarityStillPlaceTheCrop) {
  DlibOptions o;
  o.jitterBoxes = 6;
  o.similarity = SimilarityFit{0.0, 0.5, 1.0, 2.0, 0.0, 0.0};  // the --align detect weights: no mouth, eyes x2
  auto det = detector(o);
  EXPECT_EQ(det->name(), "dlib/none+jitter6");
  auto plain = detector();
  for (const char* s : {"yaleB01", "yaleB07"}) {
    auto f = frontal(s);
    ASSERT_TRUE(f) << s;
    auto faces = det->detect(view(*f));
    auto ref = plain->detect(view(*f));
    ASSERT_TRUE(faces.ok() && ref.ok());
    ASSERT_EQ(faces->size(), 1u) << s;
    ASSERT_EQ(ref->size(), 1u) << s;
    const FaceObservation& face = faces->front();
    EXPECT_NEAR(face.scale, 1.0, 0.12) << s;
    EXPECT_LT((face.offset - kCropOrigin).norm(), 15.0) << s;
    // The median of seven fits stays close to the single fit on a frontal-lit face.
    double sum2 = 0;
    for (std::size_t i = 0; i < 68; ++i) sum2 += (face.landmarks[i] - ref->front().landmarks[i]).squaredNorm();
    EXPECT_LT(std::sqrt(sum2 / 68), 3.0) << s;
  }
  DlibOptions bad;
  bad.jitterBoxes = 7;
  EXPECT_FALSE(DlibFaceDetector::create(*model_, bad).ok());
  bad.jitterBoxes = 2;
  bad.jitterFraction = 0.6;
  EXPECT_FALSE(DlibFaceDetector::create(*model_, bad).ok());
  bad.jitterFraction = 0.05;
  bad.similarity.eyes = -1;
  EXPECT_FALSE(DlibFaceDetector::create(*model_, bad).ok());
}

TEST_F(DlibTest, BadFramesAndOptionsAreClearErrors) {
  auto det = detector();
  EXPECT_FALSE(det->detect(ImageView{}).ok());
  std::vector<std::uint8_t> buf(64 * 64);
  auto stride = det->detect(ImageView{buf.data(), 64, 64, 32, PixelFormat::Gray8});
  ASSERT_FALSE(stride.ok());
  EXPECT_NE(stride.error().message.find("stride"), std::string::npos);
  auto none = det->detect(ImageView{buf.data(), 64, 64, 64, PixelFormat::Gray8});  // black: no face, no error
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  DlibOptions bad;
  bad.model.points.resize(5);
  EXPECT_FALSE(DlibFaceDetector::create(*model_, bad).ok());
  DlibOptions badPre;
  badPre.preprocess.resize = 9;
  EXPECT_FALSE(DlibFaceDetector::create(*model_, badPre).ok());
  EXPECT_FALSE(det->fitLandmarks(ImageView{buf.data(), 64, 64, 64, PixelFormat::Gray8}, Rect{0, 0, 0, 0}).ok());
}

TEST_F(DlibTest, TrackerFollowsAMovingFace) {
  // The frontal crop slides 4 px right and 2 px down per frame; detection every 5th frame, tracking between. Truth:
  // the first frame's detected landmarks moved by the same shift.
  for (TrackMethod method : {TrackMethod::LandmarkRefit, TrackMethod::OpticalFlow}) {
    auto det = detector();
    auto tracker = FaceTracker::create(*det, TrackerOptions{5, method, 8.0});
    ASSERT_TRUE(tracker.ok());
    auto f = frontal("yaleB06");
    ASSERT_TRUE(f);
    std::vector<Vec2> first;
    int detections = 0;
    for (int k = 0; k < 8; ++k) {
      const Vec2 shift(4.0 * k, 2.0 * k);
      cv::Mat moved;
      const cv::Matx23d m(1, 0, shift.x(), 0, 1, shift.y());
      cv::warpAffine(*f, moved, m, f->size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
      auto r = tracker->update(view(moved));
      ASSERT_TRUE(r.ok()) << r.error().message;
      ASSERT_TRUE(r->has_value()) << "lost at frame " << k;
      detections += tracker->lastWasDetection() ? 1 : 0;
      if (k == 0) first = (*r)->landmarks;
      // Inner points (17-67): the jaw line of these tight crops lies on the padding, where neither the shape
      // predictor nor the flow has texture to hold on to.
      double sum2 = 0;
      for (std::size_t i = 17; i < 68; ++i) sum2 += ((*r)->landmarks[i] - first[i] - shift).squaredNorm();
      EXPECT_LT(std::sqrt(sum2 / 51), 4.0) << "frame " << k;
    }
    EXPECT_EQ(detections, 2);  // frames 0 and 5
  }
  auto det = detector();
  EXPECT_FALSE(FaceTracker::create(*det, TrackerOptions{0, TrackMethod::LandmarkRefit, 8.0}).ok());
  EXPECT_FALSE(FaceTracker::create(*det, TrackerOptions{5, TrackMethod::LandmarkRefit, 8.0, -1.0}).ok());
}

TEST_F(DlibTest, ATrackOnAFeaturelessFrameIsLost) {
  // The user goes, leaving a blank background: the shape predictor still returns its mean shape there (a small
  // similarity residual), so only the contrast test ends the track before the next detection.
  auto f = frontal("yaleB06");
  ASSERT_TRUE(f);
  const cv::Mat blank(f->size(), CV_8UC1, cv::Scalar(128));
  for (double minContrast : {2.0, 0.0}) {
    auto det = detector();
    auto tracker = FaceTracker::create(*det, TrackerOptions{10, TrackMethod::LandmarkRefit, 8.0, minContrast});
    ASSERT_TRUE(tracker.ok());
    auto face = tracker->update(view(*f));
    ASSERT_TRUE(face.ok() && face->has_value());
    auto gone = tracker->update(view(blank));
    ASSERT_TRUE(gone.ok()) << gone.error().message;
    EXPECT_FALSE(tracker->lastWasDetection());
    if (minContrast > 0)
      EXPECT_FALSE(gone->has_value()) << "the track must end on a blank frame";
    else
      EXPECT_TRUE(gone->has_value()) << "without the contrast test the residual alone keeps it (what the test shows)";
  }
}

// ---- Haar ---------------------------------------------------------------------------------------------------------

TEST(Haar, MissingCascadeIsAClearError) {
  HaarOptions o;
  o.faceCascade = "/nonexistent/face.xml";
  auto d = HaarFaceDetector::create(o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("/nonexistent/face.xml"), std::string::npos);
  EXPECT_NE(d.error().message.find("opencv-data"), std::string::npos);
  HaarOptions e;
  e.eyeCascade = "/nonexistent/eye.xml";
  auto d2 = HaarFaceDetector::create(e);
  if (std::filesystem::exists(kDefaultFaceCascade)) {
    ASSERT_FALSE(d2.ok());
    EXPECT_NE(d2.error().message.find("eye cascade"), std::string::npos);
  }
  HaarOptions notCascade;
  notCascade.faceCascade = std::string(FACELIGHT_SOURCE_DIR) + "/CMakeLists.txt";
  EXPECT_FALSE(HaarFaceDetector::create(notCascade).ok());
}

TEST(Haar, FindsFrontalFacesAndEyesWithRollFromEq31) {
  if (!std::filesystem::exists(kDefaultFaceCascade)) GTEST_SKIP() << "opencv-data absent: " << kDefaultFaceCascade;
  if (!std::filesystem::exists(kDev)) GTEST_SKIP() << "shared data absent: " << kDev;
  auto det = HaarFaceDetector::create();
  ASSERT_TRUE(det.ok()) << det.error().message;
  int withEyes = 0, rolled = 0;
  for (const char* s : {"yaleB01", "yaleB07", "yaleB13"}) {
    auto f = frontal(s);
    ASSERT_TRUE(f);
    auto faces = (*det)->detect(view(*f));
    ASSERT_TRUE(faces.ok()) << faces.error().message;
    ASSERT_FALSE(faces->empty()) << s;
    const FaceObservation& face = faces->front();
    const Vec2 c(face.box.x + face.box.width / 2, face.box.y + face.box.height / 2);
    EXPECT_LT((c - kCropOrigin - Vec2(84, 96)).norm(), 40.0) << s;  // the box is on the pasted crop
    EXPECT_FALSE(face.poseFromLandmarks);
    if (face.landmarks.size() != 2) continue;
    ++withEyes;
    EXPECT_LT(face.landmarks[0].x(), face.landmarks[1].x());
    EXPECT_LT(std::abs(radToDeg(face.roll)), 6.0) << s;
    EXPECT_NEAR(face.scale, 1.0, 0.2) << s;
    // Rotate the frame by 7° (the frontal cascade loses these tight crops beyond ~10°): Eq. 3.1 reads it back.
    auto r = (*det)->detect(view(rotated(*f, 7)));
    ASSERT_TRUE(r.ok());
    if (!r->empty() && r->front().landmarks.size() == 2) {
      ++rolled;
      EXPECT_NEAR(radToDeg(r->front().roll), 7.0, 4.0) << s;
    }
  }
  EXPECT_GE(withEyes, 2);
  EXPECT_GE(rolled, 1);
}

TEST(Haar, BadFramesAreClearErrors) {
  if (!std::filesystem::exists(kDefaultFaceCascade)) GTEST_SKIP() << "opencv-data absent";
  auto det = HaarFaceDetector::create();
  ASSERT_TRUE(det.ok());
  EXPECT_FALSE((*det)->detect(ImageView{}).ok());
  std::vector<std::uint8_t> buf(30);
  EXPECT_FALSE((*det)->detect(ImageView{buf.data(), 5, 2, 5, PixelFormat::Yuyv}).ok());  // odd width for 4:2:2
  HaarOptions o;
  o.scaleFactor = 1.0;
  EXPECT_FALSE(HaarFaceDetector::create(o).ok());
}

}  // namespace
}  // namespace facelight::face
