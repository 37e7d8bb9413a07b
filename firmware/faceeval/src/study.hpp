#pragma once
// The studies facelight-faceeval runs. Each returns the process exit code and prints/writes its own tables.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "facelight/face/image_convert.hpp"

namespace facelight::faceeval {

struct StudyOptions {
  std::filesystem::path data;
  int padWidth = 640, padHeight = 480;  ///< each 168x192 crop is centred in a frame this size
  face::PadMode padMode = face::PadMode::MidGray;
  int every = 1;                                ///< use every k-th image of each subject (1: all)
  std::vector<std::string> combos;              ///< empty → the default list
  std::optional<std::filesystem::path> report;  ///< folder for the Markdown and CSV files
};

/// Detection rate per detector x pre-processing, by lighting angle; ms per frame; landmark consistency.
int runYalebStudy(const StudyOptions& options);
/// Mean detector boxes and landmarks on the frontal-lit crops (the constants in detector.hpp / generic_template.cpp).
int runBoxes(const StudyOptions& options);
/// Detect every N frames and track between, on synthetic motion of the crops: landmark error and ms per frame.
int runTrackStudy(const StudyOptions& options, const std::vector<int>& detectEvery);

}  // namespace facelight::faceeval
