#pragma once
// AprilTag detection (libapriltag 3, Debian's libapriltag-dev; E. Olson, "AprilTag: A robust and flexible visual
// fiducial system", ICRA 2011; J. Wang & E. Olson, "AprilTag 2", IROS 2016). Every C object the library hands out
// — the detector, the family, the zarray of detections — is owned by a RAII type the moment it exists.
//
// Zero copy: a Gray8 frame, or the Y plane of an NV12 frame, is passed to the library as an image_u8_t that borrows
// the caller's pixels with the caller's stride (the library reads any stride >= width; it never writes to its input
// — tests/tracking checks that). YUYV, RGB8 and BGR8 have no contiguous luma plane, so they are converted into a
// buffer the detector owns and reuses (one allocation for the life of the detector at a given size).
//
// Threads: one AprilTagDetector is used by one thread at a time (the tracking thread); `threads` in the settings
// is the library's own worker pool inside one detect() call.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"

struct apriltag_detector;
struct apriltag_family;

namespace facelight::tracking {

struct TagDetectorSettings {
  std::string family = "tag36h11";  ///< tag36h11, tag25h9, tag16h5, tagStandard41h12, tagStandard52h13, tagCircle21h7,
                                    ///< tagCircle49h12, tagCustom48h12
  float decimate = 2.0f;            ///< quad_decimate >= 1: quads are found on a 1/decimate image; decoding is full-res
  float sigma = 0.0f;               ///< quad_sigma, pixels, >= 0: Gaussian blur before quad search (0: none)
  int threads = 1;                  ///< library worker threads, 1..64
  bool refineEdges = true;  ///< snap quad edges to strong full-resolution gradients (costs little, helps decimate)
  double decodeSharpening = 0.25;  ///< >= 0
  int maxHammingCorrected = 2;     ///< bits the quick-decode table corrects, 0..3 (tag16h5: keep 0)
  float minDecisionMargin = 0.0f;  ///< detections below this margin are dropped (0: keep every decoded tag)

  /// Rejects the values the library would misbehave on (decimate < 1, negative sigma, threads outside 1..64, ...).
  [[nodiscard]] Status validate() const;
};

/// libapriltag reports pixel coordinates with the origin at the image's top-left corner; facelight (and OpenCV) at
/// the centre of the top-left pixel. TagDetection holds facelight coordinates: library value - 0.5.
inline constexpr double kLibraryPixelOffset = 0.5;

struct TagDetection {
  int id = -1;
  int hamming = 0;           ///< bits corrected
  float decisionMargin = 0;  ///< mean contrast margin of the data bits (library's confidence)
  std::string family;
  /// Corners in pixels, in the library's order: counter-clockwise as seen on the image (y down), starting at the
  /// tag's bottom-left — i.e. marker-frame (-s/2,-s/2), (s/2,-s/2), (s/2,s/2), (-s/2,s/2) with the marker frame of
  /// tag_pose.hpp (x right, y up as printed, z out of the tag towards the viewer).
  std::array<Vec2, 4> corners;
  Vec2 center;
  Mat3 homography;  ///< tag coordinates in [-1,1]^2 (library's y down) to facelight pixels
};

struct TagDetections {
  Timestamp stamp;  ///< the frame's timestamp, copied through
  int width = 0;
  int height = 0;
  std::vector<TagDetection> tags;
  /// true when the frame was copied: YUYV/RGB/BGR need a luma conversion, and sigma > 0 without decimation would
  /// let the library blur the caller's buffer in place. Gray8/NV12 are otherwise zero-copy.
  bool copiedFrame = false;
};

class AprilTagDetector {
 public:
  [[nodiscard]] static Result<AprilTagDetector> create(const TagDetectorSettings& settings);
  AprilTagDetector(AprilTagDetector&&) noexcept;
  AprilTagDetector& operator=(AprilTagDetector&&) noexcept;
  ~AprilTagDetector();

  /// Detect tags in one frame. The view is borrowed for the call. Detections are sorted by id, then by corners.
  [[nodiscard]] Result<TagDetections> detect(const ImageView& frame, Timestamp stamp);
  [[nodiscard]] const TagDetectorSettings& settings() const { return settings_; }
  /// Change decimate/sigma/threads/refine/sharpening without rebuilding the family's decode table.
  [[nodiscard]] Status retune(const TagDetectorSettings& settings);

 private:
  struct FamilyDeleter {
    void (*destroy)(apriltag_family*) = nullptr;
    void operator()(apriltag_family* f) const {
      if (f != nullptr && destroy != nullptr) destroy(f);
    }
  };
  struct DetectorDeleter {
    void operator()(apriltag_detector* d) const;
  };
  using FamilyPtr = std::unique_ptr<apriltag_family, FamilyDeleter>;
  using DetectorPtr = std::unique_ptr<apriltag_detector, DetectorDeleter>;

  AprilTagDetector(TagDetectorSettings settings, FamilyPtr family, DetectorPtr detector);
  void applyTuning();

  TagDetectorSettings settings_;
  // Destruction order matters: the detector references the family, so it is declared (and destroyed) after.
  FamilyPtr family_;
  DetectorPtr detector_;
  std::vector<std::uint8_t> luma_;  ///< conversion buffer for formats without a luma plane
};

/// A tag family's bit layout and codes, as the library defines them (for rendering tags and for tests).
struct TagFamilyInfo {
  std::string name;
  int totalWidth = 0;     ///< cells across the whole printed tag, white border included
  int widthAtBorder = 0;  ///< cells across the black border square = the "tag size" the pose uses
  bool reversedBorder = false;
  int nbits = 0;
  std::vector<std::uint64_t> codes;
  std::vector<std::array<int, 2>> bitXY;  ///< cell (x, y) of bit i (MSB first), relative to the border square
};
[[nodiscard]] Result<TagFamilyInfo> tagFamilyInfo(const std::string& family);

}  // namespace facelight::tracking
