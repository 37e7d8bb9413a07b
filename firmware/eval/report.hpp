#pragma once
// Tables and pictures of an evaluation: Markdown, CSV, JSON and a PNG of error against run time.
#include <filesystem>
#include <string>
#include <vector>

#include "yaleb_eval.hpp"

namespace facelight::eval {

/// The per-estimator tables (overall, by off-axis angle, per-stage ms) as Markdown.
[[nodiscard]] std::string markdownTables(const std::vector<ConfigResult>& results);
/// --align detect: detection rate (overall, per stage, per off-axis bin), detection time, and the error on the faces
/// found against the crop mode's error on the same images. `missesReadFrontal`: --align crop with the landmark pose,
/// where a missed face is read frontal rather than failed.
[[nodiscard]] std::string detectionTables(const std::vector<ConfigResult>& detect,
                                          const std::vector<ConfigResult>& crop, bool missesReadFrontal = false);
/// --align detect: the similarity found on each detected face against the crop's own alignment (scale 1, roll 0,
/// offset = where the crop was pasted): mean / p10 / median / p90 of the scale, roll and the crop's displacement.
[[nodiscard]] std::string alignmentTable(const std::vector<ImageResult>& images);
/// One CSV row per configuration: name, knobs, n, failures, median, mean, p90, ms.
[[nodiscard]] std::string sweepCsv(const std::vector<ConfigResult>& results);
/// `{"estimators":[{"name":..,"n":..,"failures":..,"median_deg":..,"mean_deg":..,"p90_deg":..,"ms_per_frame":..}]}`;
/// with `crop` (--align detect: the same estimators with crop alignment) also "found" and, on the found faces,
/// "found_median_deg" / "found_crop_median_deg" / "found_p90_deg" / "found_crop_p90_deg".
[[nodiscard]] std::string summaryJson(const std::vector<ConfigResult>& defaults,
                                      const std::vector<ConfigResult>& crop = {});
/// One row per image: subject, file, true and estimated azimuth/elevation (Yale convention), error, ms; with
/// --align detect also whether the face was found and the similarity found (scale, roll, offset, the crop's origin);
/// the head rotation the image was read with (yaw, pitch), the light's intensity, the fit's RMS residual, the light's
/// claimed 1-σ spread and confidence and, quoted (RFC 4180), why it failed.
[[nodiscard]] std::string perImageCsv(const ConfigResult& r);
/// Median error against ms per frame for every configuration, the Pareto front joined, written as a PNG.
[[nodiscard]] bool writeParetoPlot(const std::vector<ConfigResult>& results, const std::filesystem::path& png);

}  // namespace facelight::eval
