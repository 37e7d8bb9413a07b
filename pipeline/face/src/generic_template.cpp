#include <array>
#include <cmath>

#include "facelight/face/pose.hpp"

namespace facelight::face {
namespace {

// (x, y): the mean of dlib's 68 landmarks on the 18 frontal-lit crops yaleBNN_P00A+000E+00.pgm of
// ../shared/data/yaleb-dev, each centred in a 640x480 mid-gray frame, in the 168x192 crop's pixels (the crops are
// tighter than the face: the jaw line lies partly outside them). Regenerate with
// `./run facelight-faceeval boxes --data ../shared/data/yaleb-dev`, which prints this table.
constexpr std::array<std::array<double, 2>, 68> kMeanXY{{
    {-21.6, 52.7},  {-21.1, 80.1},  {-18.3, 107.1}, {-14.1, 133.7}, {-5.9, 157.8},  {8.9, 177.7},   {29.0, 194.0},
    {52.4, 207.5},  {82.1, 211.4},  {112.2, 207.5}, {137.2, 194.4}, {158.7, 177.8}, {174.7, 158.0}, {182.9, 133.3},
    {186.9, 106.6}, {190.4, 79.3},  {191.6, 51.8},  {-5.2, 29.4},   {7.5, 15.8},    {26.9, 12.2},   {46.3, 13.8},
    {65.6, 21.1},   {97.9, 20.8},   {117.7, 13.7},  {137.5, 11.7},  {157.6, 16.1},  {170.7, 30.0},  {81.9, 44.9},
    {81.6, 61.0},   {81.3, 77.5},   {80.9, 94.4},   {60.6, 111.1},  {70.9, 113.4},  {81.3, 115.7},  {91.7, 113.7},
    {102.1, 111.2}, {14.6, 48.4},   {26.2, 40.1},   {41.1, 39.9},   {54.1, 50.3},   {40.7, 53.3},   {25.8, 53.8},
    {110.6, 50.6},  {123.7, 40.1},  {138.6, 40.4},  {150.2, 49.2},  {139.2, 54.3},  {124.4, 53.9},  {41.8, 151.1},
    {55.9, 142.4},  {69.9, 137.7},  {81.0, 140.7},  {92.1, 138.1},  {106.7, 142.7}, {121.7, 150.8}, {106.8, 158.8},
    {92.9, 162.5},  {81.0, 163.3},  {69.1, 162.2},  {55.7, 158.9},  {48.3, 150.9},  {69.7, 148.4},  {81.1, 149.3},
    {92.4, 148.6},  {114.6, 150.9}, {92.2, 148.2},  {80.9, 149.2},  {69.7, 148.1},
}};

// Interocular distance of that mean shape (eye-ring centres), pixels; the depth below is in units of it.
constexpr double kIod = 97.4;

// z (into the head, relative to the plane of the eye corners), from typical adult anthropometry (nose tip ≈ 25 mm in
// front of the eye corners, ears ≈ 60 mm behind, for an interocular distance of ≈ 63 mm), shaped per feature group.
// Approximate by construction: it is a fallback and a test fixture, not a measurement.
double depth(std::size_t i, double x) {
  constexpr double cx = 82.0;  // the mean shape's vertical axis
  if (i <= 16) {               // jaw line: chin slightly forward, rising to the ears
    const double t = (static_cast<double>(i) - 8.0) / 8.0;
    return kIod * (-0.1 + 1.05 * std::pow(std::abs(t), 1.5));
  }
  if (i <= 26) {  // brows
    const double u = (x - cx) / 75.0;
    return kIod * (-0.15 + 0.35 * u * u);
  }
  if (i <= 30) return kIod * std::array<double, 4>{-0.1, -0.2, -0.3, -0.42}[i - 27];            // nose bridge to tip
  if (i <= 35) return kIod * std::array<double, 5>{-0.15, -0.22, -0.25, -0.22, -0.15}[i - 31];  // nostrils
  if (i <= 47) {  // eyes: outer corners behind, inner corners and lids near the plane
    if (i == 36 || i == 45) return kIod * 0.08;
    if (i == 39 || i == 42) return kIod * -0.02;
    return kIod * -0.03;
  }
  const double u = (x - 81.0) / 40.0;  // mouth: centre forward, corners back; inner lips a little behind the outer
  return kIod * (-0.28 + 0.15 * u * u + (i >= 60 ? 0.02 : 0.0));
}

LandmarkTemplate build() {
  LandmarkTemplate t;
  t.points.reserve(kMeanXY.size());
  for (std::size_t i = 0; i < kMeanXY.size(); ++i)
    t.points.emplace_back(kMeanXY[i][0], kMeanXY[i][1], depth(i, kMeanXY[i][0]));
  return t;
}

}  // namespace

const LandmarkTemplate& genericLandmarkTemplate() {
  static const LandmarkTemplate t = build();  // immutable after first use
  return t;
}

}  // namespace facelight::face
