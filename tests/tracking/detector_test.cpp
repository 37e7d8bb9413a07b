#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/common/pjpeg.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
}

#include "facelight/tracking/synthetic.hpp"
#include "facelight/tracking/tag_detector.hpp"

namespace facelight::tracking {
namespace {

namespace fs = std::filesystem;

// The AprilTag library's own detection test (AprilRobotics/apriltag test/test_detection.c, the version whose
// reference files ../shared/data/apriltag holds) decodes the JPEG with the library's own baseline decoder
// (pjpeg_create_from_file + pjpeg_to_u8_baseline: the Y plane, its integer IDCT), runs a default detector with
// quad_decimate = 1 and refine_edges = false (so quad_sigma 0, nthreads 1, decode_sharpening 0.25, 2 corrected
// bits), and accepts a detection when every corner coordinate, in the library's corner-origin pixels, is within
// 1e-1 px of the reference. We do the same. (libjpeg-turbo through OpenCV decodes +-1 grey level differently on
// some pixels, which alone moved 3 of the 47 corners by 0.10-0.14 px.)
constexpr double kLibraryCornerTolerance_px = 0.1;

// With the library's decoder, settings and comparison, 45 of the 47 reference detections come out identical to
// the 4 printed decimals. These two do not: Debian 12 ships libapriltag 3.3.0, and the references were recorded in
// 2024 by the library's master, after "Stop adding duplicate points to the clusters" (AprilRobotics/apriltag
// PR #308) changed which edge points the quad fit weighs. The library's own test program, built from Debian's
// 3.3.0 sources (at -O0, -O2 and -O3 -march=native alike), reports the same two mismatches by the same amounts;
// nothing on our side of the library changes them. Each is pinned by its measured deviation, so a library update
// that fixes it fails here until the entry is removed.
struct KnownLibraryVersionDifference {
  const char* stem;
  int referenceLine;  ///< 0-based line of the reference file
  double measured_px;
};
constexpr KnownLibraryVersionDifference kKnownDifferences[] = {
    {"33369213973_9d9bb4cc96_c", 2, 0.1057},
    {"34139872896_defdb2f8d9_c", 8, 0.1399},
};

struct RefDetection {
  int id;
  std::array<Vec2, 4> corners;
};

std::vector<RefDetection> readReference(const fs::path& path) {
  std::vector<RefDetection> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    RefDetection r{};
    double p[8];
    const int n = std::sscanf(line.c_str(), "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &r.id, &p[0], &p[1],
                              &p[2], &p[3], &p[4], &p[5], &p[6], &p[7]);
    EXPECT_EQ(n, 9) << path << ": cannot parse '" << line << "'";
    for (int c = 0; c < 4; ++c) r.corners[static_cast<std::size_t>(c)] = Vec2(p[2 * c], p[2 * c + 1]);
    out.push_back(r);
  }
  return out;
}

TagDetectorSettings librarySettings() {
  TagDetectorSettings s;
  s.decimate = 1.0f;
  s.refineEdges = false;
  s.sigma = 0.0f;
  s.threads = 1;
  s.decodeSharpening = 0.25;
  s.maxHammingCorrected = 2;
  return s;
}

// The JPEG decoded as the library's test decodes it, copied into a Mat (the library's image_u8 is freed here).
cv::Mat decodeLikeTheLibrary(const fs::path& jpg) {
  int err = 0;
  pjpeg_t* pj = pjpeg_create_from_file(jpg.c_str(), 0, &err);
  if (pj == nullptr) return {};
  image_u8_t* im = pjpeg_to_u8_baseline(pj);
  cv::Mat out;
  if (im != nullptr) {
    out = cv::Mat(im->height, im->width, CV_8UC1);
    for (int y = 0; y < im->height; ++y)
      std::memcpy(out.ptr(y), im->buf + y * im->stride, static_cast<std::size_t>(im->width));
    image_u8_destroy(im);
  }
  pjpeg_destroy(pj);
  return out;
}

// Largest coordinate difference in the library's pixel convention (origin at the image corner): add the offset back.
double maxCornerDelta(const TagDetection& d, const RefDetection& r) {
  double m = 0;
  for (std::size_t c = 0; c < 4; ++c) {
    const Vec2 lib = d.corners[c] + Vec2::Constant(kLibraryPixelOffset);
    m = std::max({m, std::abs(lib.x() - r.corners[c].x()), std::abs(lib.y() - r.corners[c].y())});
  }
  return m;
}

const char* const kPhotographs[] = {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c", "34139872896_defdb2f8d9_c"};

TEST(TagDetectorReal, LibraryTestPhotographs) {
  const fs::path dir = fs::path(FACELIGHT_SHARED_DIR) / "data" / "apriltag";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared AprilTag photographs not found at " << dir;
  Result<AprilTagDetector> det = AprilTagDetector::create(librarySettings());
  ASSERT_TRUE(det.ok()) << det.error().message;
  int images = 0, total = 0, within = 0;
  for (const char* stem : kPhotographs) {
    const fs::path jpg = dir / (std::string(stem) + ".jpg"), txt = dir / (std::string(stem) + ".txt");
    if (!fs::exists(jpg) || !fs::exists(txt)) GTEST_SKIP() << "missing " << jpg << " or " << txt;
    const cv::Mat gray = decodeLikeTheLibrary(jpg);
    ASSERT_FALSE(gray.empty()) << jpg;
    const std::vector<RefDetection> ref = readReference(txt);
    ASSERT_FALSE(ref.empty()) << txt;
    Result<TagDetections> got = det->detect(viewOf(gray), Timestamp{});
    ASSERT_TRUE(got.ok()) << got.error().message;
    EXPECT_EQ(got->tags.size(), ref.size()) << stem << ": detection count";
    std::vector<bool> used(got->tags.size(), false);
    for (std::size_t line = 0; line < ref.size(); ++line) {
      const RefDetection& r = ref[line];
      double best = 1e9;
      std::size_t bestIdx = 0;
      for (std::size_t i = 0; i < got->tags.size(); ++i) {
        if (used[i] || got->tags[i].id != r.id) continue;
        const double d = maxCornerDelta(got->tags[i], r);
        if (d < best) best = d, bestIdx = i;
      }
      const KnownLibraryVersionDifference* known = nullptr;
      for (const KnownLibraryVersionDifference& k : kKnownDifferences)
        if (std::string(k.stem) == stem && static_cast<std::size_t>(k.referenceLine) == line) known = &k;
      if (known != nullptr) {
        EXPECT_NEAR(best, known->measured_px, 1e-3)
            << stem << " line " << line << ": the known libapriltag 3.3.0 difference changed; re-measure";
      } else {
        EXPECT_LE(best, kLibraryCornerTolerance_px)
            << stem << ": reference line " << line << " (tag " << r.id << " at " << r.corners[0].transpose()
            << ") not matched within the library's 0.1 px";
        if (best <= kLibraryCornerTolerance_px) ++within;
      }
      if (best <= 0.2) used[bestIdx] = true;
      ++total;
    }
    ++images;
  }
  EXPECT_EQ(images, 3);
  EXPECT_EQ(total, 47);  // the reference files list 47 detections
  EXPECT_EQ(within, 45);
}

// The wrapper adds nothing: on the same pixels it reports exactly what a bare libapriltag detector reports (shifted
// by the pixel-origin convention only), with no copy of a Gray8 frame.
TEST(TagDetectorReal, WrapperEqualsTheBareLibraryOnThePhotographs) {
  const fs::path dir = fs::path(FACELIGHT_SHARED_DIR) / "data" / "apriltag";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared AprilTag photographs not found at " << dir;
  Result<AprilTagDetector> det = AprilTagDetector::create(librarySettings());
  ASSERT_TRUE(det.ok());
  apriltag_family_t* fam = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  td->quad_decimate = 1;
  td->refine_edges = false;
  apriltag_detector_add_family(td, fam);
  for (const char* stem : kPhotographs) {
    const fs::path jpg = dir / (std::string(stem) + ".jpg");
    if (!fs::exists(jpg)) GTEST_SKIP() << "missing " << jpg;
    cv::Mat gray = decodeLikeTheLibrary(jpg);
    ASSERT_FALSE(gray.empty());
    image_u8_t im{gray.cols, gray.rows, static_cast<std::int32_t>(gray.step[0]), gray.data};
    zarray_t* raw = apriltag_detector_detect(td, &im);
    Result<TagDetections> got = det->detect(viewOf(gray), Timestamp{});
    ASSERT_TRUE(got.ok());
    EXPECT_FALSE(got->copiedFrame);
    ASSERT_EQ(static_cast<std::size_t>(zarray_size(raw)), got->tags.size()) << stem;
    int matched = 0;
    for (int i = 0; i < zarray_size(raw); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(raw, i, &d);
      for (const TagDetection& t : got->tags) {
        bool same = t.id == d->id;
        for (std::size_t c = 0; c < 4 && same; ++c)
          same = t.corners[c].x() + kLibraryPixelOffset == d->p[c][0] &&
                 t.corners[c].y() + kLibraryPixelOffset == d->p[c][1];
        matched += same ? 1 : 0;
      }
    }
    EXPECT_EQ(matched, zarray_size(raw)) << stem;
    apriltag_detections_destroy(raw);
  }
  apriltag_detector_destroy(td);
  tag36h11_destroy(fam);
}

TEST(TagFamily, BitmapMatchesLibraryRendering) {
  // Independent oracle: the library's own apriltag_to_image for the same family and id.
  struct Fam {
    const char* name;
    apriltag_family_t* (*create)();
    void (*destroy)(apriltag_family_t*);
  };
  for (const Fam& f :
       {Fam{"tag36h11", tag36h11_create, tag36h11_destroy}, Fam{"tag25h9", tag25h9_create, tag25h9_destroy},
        Fam{"tag16h5", tag16h5_create, tag16h5_destroy}}) {
    Result<TagFamilyInfo> info = tagFamilyInfo(f.name);
    ASSERT_TRUE(info.ok()) << info.error().message;
    apriltag_family_t* lib = f.create();
    ASSERT_EQ(info->codes.size(), lib->ncodes);
    for (std::uint32_t id = 0; id < lib->ncodes; id += 1) {
      Result<cv::Mat> mine = tagBitmap(*info, static_cast<int>(id));
      ASSERT_TRUE(mine.ok()) << mine.error().message;
      image_u8_t* ref = apriltag_to_image(lib, static_cast<int>(id));
      ASSERT_EQ(ref->width, mine->cols);
      int diff = 0;
      for (int y = 0; y < ref->height; ++y)
        for (int x = 0; x < ref->width; ++x) diff += ref->buf[y * ref->stride + x] != mine->at<std::uint8_t>(y, x);
      // libapriltag exports no image_u8_destroy; the library allocates both the struct and buf with calloc.
      std::free(ref->buf);
      std::free(ref);
      ASSERT_EQ(diff, 0) << f.name << " id " << id;
    }
    f.destroy(lib);
  }
  Result<TagFamilyInfo> reversed = tagFamilyInfo("tagStandard41h12");
  ASSERT_TRUE(reversed.ok());
  EXPECT_FALSE(tagBitmap(*reversed, 0).ok());
  EXPECT_FALSE(tagBitmap(*tagFamilyInfo("tag36h11"), 587).ok());
}

struct Scene {
  CameraIntrinsics camera = pinholeFromFov(640, 480, degToRad(60));
  Iso3 T_cam_tag;
  double tagSize_m = 0.16;
  cv::Mat image;
};

Scene frontalScene(int id = 7, double distance_m = 0.8, double angle = degToRad(20), double roll = degToRad(10)) {
  Scene s;
  s.T_cam_tag = lookAtTarget(distance_m, angle, roll);
  Result<TagFamilyInfo> fam = tagFamilyInfo("tag36h11");
  Result<PlanarTarget> t = tagTarget(*fam, id, s.tagSize_m, s.T_cam_tag);
  s.image = renderScene(s.camera, {*t});
  return s;
}

TEST(TagDetectorSynthetic, CornersAndOrderMatchTheMarkerFrame) {
  const Scene s = frontalScene();
  TagDetectorSettings settings;
  settings.decimate = 1.0f;
  Result<AprilTagDetector> det = AprilTagDetector::create(settings);
  ASSERT_TRUE(det.ok());
  Result<TagDetections> got = det->detect(viewOf(s.image), Timestamp{std::chrono::milliseconds(1234)});
  ASSERT_TRUE(got.ok()) << got.error().message;
  ASSERT_EQ(got->tags.size(), 1u);
  EXPECT_EQ(got->stamp.sinceEpoch, std::chrono::milliseconds(1234));
  EXPECT_EQ(got->tags[0].id, 7);
  EXPECT_FALSE(got->copiedFrame);
  const double h = 0.5 * s.tagSize_m;
  const std::array<Vec3, 4> marker{Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
  for (std::size_t c = 0; c < 4; ++c) {
    const Vec2 expect = s.camera.project(s.T_cam_tag * marker[c]);
    EXPECT_LT((got->tags[0].corners[c] - expect).norm(), 0.2)
        << "corner " << c << " delta " << (got->tags[0].corners[c] - expect).transpose();
  }
}

TEST(TagDetectorSynthetic, ExplicitStrideIsZeroCopyAndInputUntouched) {
  const Scene s = frontalScene(42);
  // The same pixels inside a wider buffer whose padding is noise: the detector must honour the stride.
  const std::size_t stride = 640 + 77;
  std::vector<std::uint8_t> buf(stride * 480);
  cv::Mat padded(480, static_cast<int>(stride), CV_8UC1, buf.data());
  cv::randu(padded, 0, 255);
  s.image.copyTo(padded(cv::Rect(0, 0, 640, 480)));
  const std::vector<std::uint8_t> before = buf;
  ImageView v{buf.data(), 640, 480, stride, PixelFormat::Gray8};

  Result<AprilTagDetector> det = AprilTagDetector::create({});
  ASSERT_TRUE(det.ok());
  for (bool refine : {false, true}) {
    for (float sigma : {0.0f, 0.8f}) {
      for (float dec : {1.0f, 2.0f}) {
        TagDetectorSettings settings;
        settings.decimate = dec;
        settings.sigma = sigma;
        settings.refineEdges = refine;
        ASSERT_TRUE(det->retune(settings).ok());
        Result<TagDetections> a = det->detect(viewOf(s.image), Timestamp{});
        Result<TagDetections> b = det->detect(v, Timestamp{});
        ASSERT_TRUE(a.ok() && b.ok());
        ASSERT_EQ(a->tags.size(), 1u);
        ASSERT_EQ(b->tags.size(), 1u);
        // Zero copy except where the library would blur the borrowed frame in place.
        EXPECT_EQ(b->copiedFrame, sigma > 0 && dec <= 1) << "sigma " << sigma << " decimate " << dec;
        for (std::size_t c = 0; c < 4; ++c) EXPECT_EQ(a->tags[0].corners[c], b->tags[0].corners[c]);
        EXPECT_TRUE(buf == before) << "the detector wrote into its input";
      }
    }
  }
}

TEST(TagDetectorSynthetic, ColourAndNv12FormatsGiveTheSameTag) {
  const Scene s = frontalScene(3);
  Result<AprilTagDetector> det = AprilTagDetector::create({});
  ASSERT_TRUE(det.ok());
  Result<TagDetections> gray = det->detect(viewOf(s.image), Timestamp{});
  ASSERT_TRUE(gray.ok());
  ASSERT_EQ(gray->tags.size(), 1u);

  cv::Mat bgr;
  cv::cvtColor(s.image, bgr, cv::COLOR_GRAY2BGR);
  Result<TagDetections> colour = det->detect(viewOf(bgr), Timestamp{});
  ASSERT_TRUE(colour.ok());
  EXPECT_TRUE(colour->copiedFrame);
  ASSERT_EQ(colour->tags.size(), 1u);
  EXPECT_EQ(colour->tags[0].corners[0], gray->tags[0].corners[0]);

  // NV12: the Y plane then a half-size UV plane; the detector reads only Y, in place.
  std::vector<std::uint8_t> nv12(640 * 480 * 3 / 2, 128);
  for (int y = 0; y < 480; ++y) std::memcpy(&nv12[static_cast<std::size_t>(y) * 640], s.image.ptr(y), 640);
  Result<TagDetections> n = det->detect(ImageView{nv12.data(), 640, 480, 640, PixelFormat::Nv12}, Timestamp{});
  ASSERT_TRUE(n.ok());
  EXPECT_FALSE(n->copiedFrame);
  ASSERT_EQ(n->tags.size(), 1u);
  EXPECT_EQ(n->tags[0].corners[2], gray->tags[0].corners[2]);

  // YUYV: luma on even bytes.
  std::vector<std::uint8_t> yuyv(640 * 2 * 480, 128);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) yuyv[static_cast<std::size_t>(y) * 1280 + 2 * x] = s.image.at<std::uint8_t>(y, x);
  Result<TagDetections> yv = det->detect(ImageView{yuyv.data(), 640, 480, 1280, PixelFormat::Yuyv}, Timestamp{});
  ASSERT_TRUE(yv.ok());
  ASSERT_EQ(yv->tags.size(), 1u);
  EXPECT_EQ(yv->tags[0].corners[1], gray->tags[0].corners[1]);
}

TEST(TagDetectorSettingsTest, RejectsBadSettingsAndFrames) {
  TagDetectorSettings s;
  s.family = "tag99h1";
  Result<AprilTagDetector> unknown = AprilTagDetector::create(s);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("tag99h1"), std::string::npos);
  s = {};
  s.decimate = 0.5f;
  EXPECT_FALSE(s.validate().ok());
  s = {};
  s.threads = 0;
  EXPECT_FALSE(s.validate().ok());
  s = {};
  s.sigma = -1;
  EXPECT_FALSE(s.validate().ok());
  s = {};
  s.sigma = std::nanf("");
  EXPECT_FALSE(s.validate().ok());
  s = {};
  s.maxHammingCorrected = 4;
  EXPECT_FALSE(s.validate().ok());

  Result<AprilTagDetector> det = AprilTagDetector::create({});
  ASSERT_TRUE(det.ok());
  std::vector<std::uint8_t> px(100 * 100);
  EXPECT_FALSE(det->detect(ImageView{px.data(), 100, 100, 50, PixelFormat::Gray8}, Timestamp{}).ok());
  EXPECT_FALSE(det->detect(ImageView{nullptr, 100, 100, 100, PixelFormat::Gray8}, Timestamp{}).ok());
  TagDetectorSettings other;
  other.family = "tag25h9";
  EXPECT_FALSE(det->retune(other).ok());
  TagDetectorSettings faster;
  faster.decimate = 3.0f;
  EXPECT_TRUE(det->retune(faster).ok());
  EXPECT_EQ(det->settings().decimate, 3.0f);

  // Move keeps the C objects alive exactly once.
  AprilTagDetector moved = std::move(*det);
  const Scene scene = frontalScene(5);
  Result<TagDetections> r = moved.detect(viewOf(scene.image), Timestamp{});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->tags.size(), 1u);
}

}  // namespace
}  // namespace facelight::tracking
