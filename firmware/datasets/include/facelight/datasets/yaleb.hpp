#pragma once
// The Extended Yale Face Database B (cropped) as laid out in ../shared/data/yaleb-dev: one folder per subject
// (yaleBNN/), 168x192 PGM crops named yaleBNN_P00A+050E-20.pgm (flash azimuth +50°, elevation −20°), `*.pgm.bad`
// files that the original release flagged as corrupted, and one yaleBNN_P00_Ambient.pgm per subject (some 640x480 with
// a '#' header comment). Positive azimuth lights the subject's right cheek, which is on the image's LEFT (checked
// on the data: the data README's wording "the side of the face on the image's right" reads the other way).
//
// Georghiades, Belhumeur & Kriegman, PAMI 2001; Lee, Ho & Kriegman, PAMI 2005.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::datasets {

struct YaleImage {
  std::string subject;  ///< "yaleB01"
  std::filesystem::path file;
  double azimuth_deg = 0;  ///< flash azimuth as the file name gives it
  double elevation_deg = 0;
  /// Direction towards the flash in the camera frame (conventions.hpp: cameraFromAzimuthElevation).
  [[nodiscard]] Vec3 lightDirection() const {
    return cameraFromAzimuthElevation(degToRad(azimuth_deg), degToRad(elevation_deg));
  }
};

struct YaleSubject {
  std::string name;
  std::vector<YaleImage> images;                  ///< the usable flash images, sorted by file name
  std::optional<std::filesystem::path> ambient;   ///< the ambient (no flash) image, if present
  std::vector<std::filesystem::path> flaggedBad;  ///< *.pgm.bad files: skipped on purpose, counted
};

struct YaleDataset {
  std::filesystem::path root;
  std::vector<YaleSubject> subjects;  ///< sorted by name
  /// Where the angles came from: the folder's MANIFEST.csv, or the file names.
  bool fromManifest = false;
  /// With a manifest: .pgm files in the subject folders that it does not list (not read, counted).
  std::size_t unlisted = 0;
  [[nodiscard]] std::size_t imageCount() const;
  [[nodiscard]] std::size_t badCount() const;
};

/// The subject's image lit closest to the camera axis (Yale B's A+000E+00 flash; the first of equals); null if it
/// has none. The landmarks of a subject are measured on it: the least shadow.
[[nodiscard]] const YaleImage* mostFrontalLit(const YaleSubject& subject);

/// Parses "yaleB01_P00A+050E-20.pgm" into its subject and angles: SUBJECT_PnnA±azE±el.pgm, the angles signed
/// decimals (a light anywhere: "A+012.5E-07.25"); nullopt for any other name.
[[nodiscard]] std::optional<YaleImage> parseYaleName(const std::filesystem::path& file);

/// Scans a dataset folder: one sub-folder per subject. With a MANIFEST.csv at its root (header naming at least
/// subject, file, azimuth_deg, elevation_deg; optional status: ok (default), bad, ambient), that is the list: the
/// angles are the manifest's (plain decimals, as in the names), any subject folder name, each listed file must exist,
/// and a name that also carries angles must agree with them (0.01°). Without one, every sub-folder's
/// SUBJECT_PnnA±azE±el.pgm files
/// (*.pgm.bad flagged, *_Ambient.pgm the ambient; a folder with none of them is not a subject). Errors: the folder is
/// missing or not a folder, holds no subject, or a manifest line is malformed, names a missing file, an angle out of
/// range or one its file name contradicts.
[[nodiscard]] Result<YaleDataset> scanYaleDataset(const std::filesystem::path& root);

}  // namespace facelight::datasets
