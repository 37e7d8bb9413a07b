#include "facelight/tracking/tag_detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

namespace facelight::tracking {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
};

const FamilyEntry* findFamily(const std::string& name) {
  for (const FamilyEntry& e : kFamilies)
    if (name == e.name) return &e;
  return nullptr;
}

std::string familyList() {
  std::string s;
  for (const FamilyEntry& e : kFamilies) s += (s.empty() ? "" : ", ") + std::string(e.name);
  return s;
}

struct ZarrayDetections {
  zarray_t* z = nullptr;
  explicit ZarrayDetections(zarray_t* p) : z(p) {}
  ZarrayDetections(const ZarrayDetections&) = delete;
  ZarrayDetections& operator=(const ZarrayDetections&) = delete;
  ~ZarrayDetections() {
    if (z != nullptr) apriltag_detections_destroy(z);
  }
};

}  // namespace

Status TagDetectorSettings::validate() const {
  if (findFamily(family) == nullptr)
    return makeError("tag detector: unknown family '" + family + "' (known: " + familyList() + ")");
  if (!std::isfinite(decimate) || decimate < 1.0f)
    return makeError("tag detector: decimate " + std::to_string(decimate) + " must be >= 1");
  if (!std::isfinite(sigma) || sigma < 0.0f)
    return makeError("tag detector: sigma " + std::to_string(sigma) + " px must be >= 0");
  if (threads < 1 || threads > 64)
    return makeError("tag detector: threads " + std::to_string(threads) + " must be in 1..64");
  if (!std::isfinite(decodeSharpening) || decodeSharpening < 0)
    return makeError("tag detector: decode sharpening must be >= 0");
  if (maxHammingCorrected < 0 || maxHammingCorrected > 3)
    return makeError("tag detector: max hamming corrected " + std::to_string(maxHammingCorrected) + " must be in 0..3");
  if (!std::isfinite(minDecisionMargin) || minDecisionMargin < 0)
    return makeError("tag detector: min decision margin must be >= 0");
  return {};
}

void AprilTagDetector::DetectorDeleter::operator()(apriltag_detector* d) const {
  if (d != nullptr) apriltag_detector_destroy(d);
}

AprilTagDetector::AprilTagDetector(TagDetectorSettings settings, FamilyPtr family, DetectorPtr detector)
    : settings_(std::move(settings)), family_(std::move(family)), detector_(std::move(detector)) {}
AprilTagDetector::AprilTagDetector(AprilTagDetector&&) noexcept = default;
AprilTagDetector& AprilTagDetector::operator=(AprilTagDetector&& other) noexcept {
  if (this != &other) {
    detector_.reset();  // release the detector before the family it references
    settings_ = std::move(other.settings_);
    family_ = std::move(other.family_);
    detector_ = std::move(other.detector_);
    luma_ = std::move(other.luma_);
  }
  return *this;
}
AprilTagDetector::~AprilTagDetector() { detector_.reset(); }

Result<AprilTagDetector> AprilTagDetector::create(const TagDetectorSettings& settings) {
  if (Status s = settings.validate(); !s) return s.error();
  const FamilyEntry* entry = findFamily(settings.family);
  FamilyPtr family(entry->create(), FamilyDeleter{entry->destroy});
  if (!family) return makeError("tag detector: creating family '" + settings.family + "' failed");
  DetectorPtr detector(apriltag_detector_create());
  if (!detector) return makeError("tag detector: apriltag_detector_create failed");
  // The quick-decode table for `bits` corrected errors; the library reports allocation failure only by errno,
  // so an empty table is checked through a detection of nothing below (it would crash, not return).
  apriltag_detector_add_family_bits(detector.get(), family.get(), settings.maxHammingCorrected);
  AprilTagDetector d(settings, std::move(family), std::move(detector));
  d.applyTuning();
  return d;
}

void AprilTagDetector::applyTuning() {
  detector_->quad_decimate = settings_.decimate;
  detector_->quad_sigma = settings_.sigma;
  detector_->nthreads = settings_.threads;
  detector_->refine_edges = settings_.refineEdges;
  detector_->decode_sharpening = settings_.decodeSharpening;
}

Status AprilTagDetector::retune(const TagDetectorSettings& s) {
  if (Status v = s.validate(); !v) return v;
  if (s.family != settings_.family || s.maxHammingCorrected != settings_.maxHammingCorrected)
    return makeError("tag detector: retune cannot change the family or the corrected bits; create a new detector");
  settings_ = s;
  applyTuning();
  return {};
}

Result<TagDetections> AprilTagDetector::detect(const ImageView& frame, Timestamp stamp) {
  if (Status s = frame.validate(); !s) return makeError("tag detector: " + s.error().message);
  if (frame.stride > static_cast<std::size_t>(INT32_MAX))
    return makeError("tag detector: stride " + std::to_string(frame.stride) + " does not fit the library's int32");
  TagDetections out;
  out.stamp = stamp;
  out.width = frame.width;
  out.height = frame.height;

  const std::uint8_t* luma = nullptr;
  std::size_t lumaStride = 0;
  switch (frame.format) {
    case PixelFormat::Gray8:
    case PixelFormat::Nv12:  // the Y plane comes first with the view's stride
      luma = frame.data;
      lumaStride = frame.stride;
      if (settings_.sigma > 0.0f && settings_.decimate <= 1.0f) {
        // libapriltag 3.3 blurs its input IN PLACE when it does not decimate (quad_im aliases im_orig); the frame
        // is borrowed and may be shared, so this one combination pays for a copy (tests/tracking checks it).
        const std::size_t w = static_cast<std::size_t>(frame.width);
        luma_.resize(w * static_cast<std::size_t>(frame.height));
        for (int y = 0; y < frame.height; ++y)
          std::memcpy(luma_.data() + static_cast<std::size_t>(y) * w, frame.row(y), w);
        luma = luma_.data();
        lumaStride = w;
        out.copiedFrame = true;
      }
      break;
    case PixelFormat::Yuyv:
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8: {
      const std::size_t w = static_cast<std::size_t>(frame.width);
      luma_.resize(w * static_cast<std::size_t>(frame.height));
      for (int y = 0; y < frame.height; ++y) {
        const std::uint8_t* src = frame.row(y);
        std::uint8_t* dst = luma_.data() + static_cast<std::size_t>(y) * w;
        if (frame.format == PixelFormat::Yuyv) {
          for (std::size_t x = 0; x < w; ++x) dst[x] = src[2 * x];
        } else {
          // ITU-R BT.601 luma with integer weights (77, 150, 29)/256, what cv::cvtColor uses for 8-bit.
          const bool rgb = frame.format == PixelFormat::Rgb8;
          for (std::size_t x = 0; x < w; ++x) {
            const unsigned r = src[3 * x + (rgb ? 0 : 2)], g = src[3 * x + 1], b = src[3 * x + (rgb ? 2 : 0)];
            dst[x] = static_cast<std::uint8_t>((77 * r + 150 * g + 29 * b + 128) >> 8);
          }
        }
      }
      luma = luma_.data();
      lumaStride = w;
      out.copiedFrame = true;
      break;
    }
  }

  // image_u8_t has const size members; it borrows the pixels. The library takes a non-const pointer; with the
  // blur-in-place case copied above it only reads its input.
  image_u8_t im{frame.width, frame.height, static_cast<std::int32_t>(lumaStride), const_cast<std::uint8_t*>(luma)};
  ZarrayDetections dets(apriltag_detector_detect(detector_.get(), &im));
  if (dets.z == nullptr) return makeError("tag detector: apriltag_detector_detect returned no result");

  const int n = zarray_size(dets.z);
  out.tags.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(dets.z, i, &det);
    if (det->decision_margin < settings_.minDecisionMargin) continue;
    TagDetection t;
    t.id = det->id;
    t.hamming = det->hamming;
    t.decisionMargin = det->decision_margin;
    t.family = settings_.family;
    // The library puts the origin at the top-left CORNER of the image (pixel centres at +0.5); ours is the centre
    // of the top-left pixel (conventions.hpp). Shift by -0.5 here, once.
    for (int c = 0; c < 4; ++c)
      t.corners[static_cast<std::size_t>(c)] =
          Vec2(det->p[c][0] - kLibraryPixelOffset, det->p[c][1] - kLibraryPixelOffset);
    t.center = Vec2(det->c[0] - kLibraryPixelOffset, det->c[1] - kLibraryPixelOffset);
    Mat3 h;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h(r, c) = MATD_EL(det->H, r, c);
    Mat3 shift = Mat3::Identity();
    shift(0, 2) = shift(1, 2) = -kLibraryPixelOffset;
    t.homography = shift * h;
    out.tags.push_back(std::move(t));
  }
  std::sort(out.tags.begin(), out.tags.end(), [](const TagDetection& a, const TagDetection& b) {
    if (a.id != b.id) return a.id < b.id;
    return std::tie(a.corners[0].x(), a.corners[0].y()) < std::tie(b.corners[0].x(), b.corners[0].y());
  });
  return out;
}

Result<TagFamilyInfo> tagFamilyInfo(const std::string& name) {
  const FamilyEntry* entry = findFamily(name);
  if (entry == nullptr) return makeError("tag family: unknown family '" + name + "' (known: " + familyList() + ")");
  std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> f(entry->create(), entry->destroy);
  if (!f) return makeError("tag family: creating '" + name + "' failed");
  TagFamilyInfo info;
  info.name = name;
  info.totalWidth = f->total_width;
  info.widthAtBorder = f->width_at_border;
  info.reversedBorder = f->reversed_border;
  info.nbits = static_cast<int>(f->nbits);
  info.codes.assign(f->codes, f->codes + f->ncodes);
  info.bitXY.reserve(f->nbits);
  for (std::uint32_t i = 0; i < f->nbits; ++i)
    info.bitXY.push_back({static_cast<int>(f->bit_x[i]), static_cast<int>(f->bit_y[i])});
  return info;
}

}  // namespace facelight::tracking
