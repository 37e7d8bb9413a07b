// facelight-faceeval yaleb: detection rate by lighting angle, ms per frame and landmark consistency for every
// detector x pre-processing combination, plus the best fallback chain of combinations.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>

#include "common.hpp"
#include "report.hpp"
#include "study.hpp"

namespace facelight::faceeval {
namespace {

const std::vector<std::string> kDefaultCombos{"haar/none",
                                              "haar/histeq",
                                              "haar/clahe2",
                                              "haar/gamma0.5",
                                              "haar/gamma0.5+clahe2",
                                              "dlib/none",
                                              "dlib/histeq",
                                              "dlib/clahe2",
                                              "dlib/gamma0.5",
                                              "dlib/gamma0.5+clahe2",
                                              "dlib/clahe4",
                                              "dlib/none+thr-0.5",
                                              "dlib/clahe2+thr-0.5",
                                              "dlib/gamma0.5+clahe2+refine",
                                              "dlib/x0.5",
                                              "dlib/clahe2+x0.5"};

constexpr std::array<double, 5> kBinUpper{20, 45, 70, 90, 1e9};
const std::array<const char*, 5> kBinName{"0-20", "20-45", "45-70", "70-90", ">90"};
std::size_t binOf(double deg) {
  std::size_t b = 0;
  while (deg > kBinUpper[b]) ++b;
  return b;
}

struct Outcome {
  bool found = false;      ///< the best face is the pasted one
  bool falseFace = false;  ///< a face was reported but it is not the pasted one
  double ms = 0;
  std::vector<Vec2> landmarks;            ///< crop pixels
  std::optional<face::Similarity2> crop;  ///< model crop → image, with the image shifted to crop pixels
};

/// The reported face is the pasted crop when its box centre lies inside the crop and its size is face-like.
bool isThePastedFace(const FaceObservation& f, const cv::Point& origin, int cropW, int cropH) {
  const double cx = f.box.x + f.box.width / 2 - origin.x, cy = f.box.y + f.box.height / 2 - origin.y;
  return cx >= 0 && cx < cropW && cy >= 0 && cy < cropH && f.box.width > 0.4 * cropW && f.box.width < 2.5 * cropW;
}

/// RMS over the crop's four corners of the distance between two placements of the model crop (image pixels).
double placementDistance(const face::Similarity2& a, const face::Similarity2& b) {
  double s = 0;
  for (const Vec2& c : {Vec2(0, 0), Vec2(168, 0), Vec2(0, 192), Vec2(168, 192)})
    s += (a.apply(c) - b.apply(c)).squaredNorm();
  return std::sqrt(s / 4);
}

struct Row {
  std::string name;
  std::size_t n = 0, found = 0, falseFaces = 0;
  std::array<std::size_t, 5> binN{}, binFound{};
  double msMedian = 0, msMean = 0;
  double spread_px = NAN, align_px = NAN;
};

Row summarise(const std::string& name, const std::vector<Sample>& samples, const std::vector<Outcome>& out,
              std::size_t subjects) {
  Row r;
  r.name = name;
  std::vector<double> ms;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::size_t b = binOf(samples[i].lightAngle_deg);
    ++r.n;
    ++r.binN[b];
    if (out[i].found) {
      ++r.found;
      ++r.binFound[b];
    }
    if (out[i].falseFace) ++r.falseFaces;
    ms.push_back(out[i].ms);
  }
  r.msMedian = median(ms);
  r.msMean = mean(ms);
  // Landmark consistency: the crops are aligned, so a subject's landmarks should not move with the light. Spread:
  // RMS distance of each landmark from its mean over that subject's detected images, averaged over landmarks
  // (inner points 17-67 for dlib, the two eyes for Haar), then the median over subjects. Alignment: RMS corner
  // distance between the similarity found and the one on the same subject's frontal-lit image.
  std::vector<double> spreads, aligns;
  for (std::size_t s = 0; s < subjects; ++s) {
    std::vector<const Outcome*> mine;
    const Outcome* frontal = nullptr;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (samples[i].subject == s && out[i].found && !out[i].landmarks.empty()) {
        mine.push_back(&out[i]);
        if (samples[i].frontal) frontal = &out[i];
      }
    // A chain may mix detectors: the spread is taken over the outcomes with the commoner landmark set (68 or 2).
    std::size_t n68 = 0;
    for (const Outcome* o : mine) n68 += o->landmarks.size() == 68 ? 1 : 0;
    const std::size_t np = 2 * n68 >= mine.size() ? 68 : 2;
    std::erase_if(mine, [&](const Outcome* o) { return o->landmarks.size() != np; });
    if (frontal && frontal->landmarks.size() != np) frontal = nullptr;
    if (mine.size() >= 3) {
      const std::size_t first = np == 68 ? 17 : 0;
      double acc = 0;
      for (std::size_t p = first; p < np; ++p) {
        Vec2 m = Vec2::Zero();
        for (const Outcome* o : mine) m += o->landmarks[p];
        m /= static_cast<double>(mine.size());
        double v = 0;
        for (const Outcome* o : mine) v += (o->landmarks[p] - m).squaredNorm();
        acc += std::sqrt(v / static_cast<double>(mine.size()));
      }
      spreads.push_back(acc / static_cast<double>(np - first));
    }
    if (frontal && frontal->crop)
      for (const Outcome* o : mine)
        if (o != frontal && o->crop) aligns.push_back(placementDistance(*o->crop, *frontal->crop));
  }
  r.spread_px = median(spreads);
  r.align_px = median(aligns);
  return r;
}

std::vector<std::string> cells(const Row& r) {
  std::vector<std::string> c{r.name, std::to_string(r.n), std::to_string(r.found),
                             fmt(100.0 * static_cast<double>(r.found) / static_cast<double>(r.n))};
  for (std::size_t b = 0; b < 5; ++b)
    c.push_back(r.binN[b] ? fmt(100.0 * static_cast<double>(r.binFound[b]) / static_cast<double>(r.binN[b])) : "-");
  c.push_back(std::to_string(r.falseFaces));
  c.push_back(fmt(r.msMedian, 1));
  c.push_back(fmt(r.msMean, 1));
  c.push_back(fmt(r.spread_px, 2));
  c.push_back(fmt(r.align_px, 2));
  return c;
}

}  // namespace

int runYalebStudy(const StudyOptions& options) {
  auto loaded = loadSamples(options);
  if (!loaded) {
    std::cerr << loaded.error().message << "\n";
    return 1;
  }
  const auto& samples = loaded->samples;
  const std::vector<std::string>& names = options.combos.empty() ? kDefaultCombos : options.combos;
  std::vector<Combo> combos;
  for (const auto& n : names) {
    auto c = parseCombo(n);
    if (!c) {
      std::cerr << c.error().message << "\n";
      return 2;
    }
    combos.push_back(*c);
  }
  std::map<std::string, std::vector<Outcome>> results;
  Progress progress("faceeval yaleb", combos.size() * samples.size());
  std::size_t readErrors = 0;
  for (const Combo& combo : combos) {
    auto det = makeDetector(combo);
    if (!det) {
      std::cerr << det.error().message << "\n";
      return 1;
    }
    std::vector<Outcome>& out = results[combo.name];
    out.resize(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      cv::Point origin;
      auto frame = paddedFrame(samples[i], options, origin);
      progress.step();
      if (!frame) {  // counted as a miss, never dropped
        ++readErrors;
        std::cerr << "\n" << frame.error().message << "\n";
        continue;
      }
      const double t0 = threadCpu_ms();
      auto faces = (*det)->detect(viewOf(*frame));
      out[i].ms = threadCpu_ms() - t0;
      if (!faces) {
        std::cerr << "\n" << samples[i].image.file.string() << ": " << faces.error().message << "\n";
        continue;
      }
      if (faces->empty()) continue;
      const FaceObservation& f = faces->front();
      if (!isThePastedFace(f, origin, 168, 192)) {
        out[i].falseFace = true;
        continue;
      }
      out[i].found = true;
      for (const Vec2& p : f.landmarks) out[i].landmarks.push_back(p - Vec2(origin.x, origin.y));
      out[i].crop = face::Similarity2{f.scale, f.roll, f.offset - Vec2(origin.x, origin.y), 0};
    }
    // A line per finished combination, so a long run shows (and keeps) its partial results.
    const Row r = summarise(combo.name, samples, out, loaded->dataset.subjects.size());
    std::cerr << "\nfaceeval: " << combo.name << ": " << r.found << "/" << r.n << " found, " << fmt(r.msMedian)
              << " CPU ms/frame\n";
  }
  progress.done();

  Table table;
  table.header = {"combination", "n", "found", "rate %"};
  for (const char* b : kBinName) table.header.push_back(std::string("rate % ") + b + "°");
  for (const char* h : {"false faces", "CPU ms/frame median", "CPU ms/frame mean", "landmark spread px", "align px"})
    table.header.push_back(h);
  std::vector<Row> rows;
  for (const Combo& c : combos) {
    rows.push_back(summarise(c.name, samples, results[c.name], loaded->dataset.subjects.size()));
    table.rows.push_back(cells(rows.back()));
  }

  // Fallback chains, greedily: start from the combination that finds most faces; add the one that finds most of the
  // faces still missed; a frame's cost is the time of every member tried until one finds the face. The chain is
  // chosen on this very data: an optimistic estimate for other faces.
  for (const bool dlibOnly : {false, true}) {
    std::vector<std::string> chain;
    std::vector<bool> found(samples.size(), false);
    std::vector<double> ms(samples.size(), 0.0);
    for (int step = 0; step < 4; ++step) {
      std::string best;
      std::size_t bestGain = 0;
      for (const Combo& c : combos) {
        if ((dlibOnly && !c.dlib) || std::find(chain.begin(), chain.end(), c.name) != chain.end()) continue;
        std::size_t gain = 0;
        for (std::size_t i = 0; i < samples.size(); ++i) gain += (!found[i] && results[c.name][i].found) ? 1 : 0;
        if (gain > bestGain) {
          bestGain = gain;
          best = c.name;
        }
      }
      if (best.empty()) break;
      for (std::size_t i = 0; i < samples.size(); ++i)
        if (!found[i]) {
          ms[i] += results[best][i].ms;
          found[i] = results[best][i].found;
        }
      chain.push_back(best);
      std::vector<Outcome> merged(samples.size());
      for (std::size_t i = 0; i < samples.size(); ++i) {
        for (const auto& name : chain)
          if (results[name][i].found) {
            merged[i] = results[name][i];
            break;
          }
        merged[i].found = found[i];
        merged[i].ms = ms[i];
      }
      std::string label = "chain: ";
      for (std::size_t k = 0; k < chain.size(); ++k) label += (k ? " → " : "") + chain[k];
      table.rows.push_back(cells(summarise(label, samples, merged, loaded->dataset.subjects.size())));
    }
  }

  const std::string how =
      "Each 168x192 crop centred in a " + std::to_string(options.padWidth) + "x" + std::to_string(options.padHeight) +
      " frame, the rest " +
      (options.padMode == face::PadMode::Replicate ? "filled by replicating the crop's edges" : "mid-gray (128)") +
      "; a face counts when the best detection's box centre is inside the pasted crop. Misses, "
      "false faces and unreadable files (" +
      std::to_string(readErrors) +
      ") all count against the rate. Light angle: between the flash direction and the camera axis. Times: CPU time of "
      "the detecting thread per frame (pre-processing, detection, landmarks), so that a shared "
      "machine does not inflate them.";
  const std::string md = "# Face detection on " + options.data.string() + "\n\n" + how + "\n\n" + table.markdown() +
                         "\nLandmark spread: per subject, RMS distance of each landmark from its mean over the "
                         "subject's detected images (crop pixels; dlib inner points 17-67, Haar the eye centres), "
                         "median over subjects. Align: RMS distance of the crop corners between the similarity found "
                         "and the one on the subject's frontal-lit image, median.\n";
  std::cout << md;
  if (options.report) {
    std::error_code ec;
    std::filesystem::create_directories(*options.report, ec);
    for (const auto& [file, text] : {std::pair{"face_detection.md", md}, std::pair{"face_detection.csv", table.csv()}})
      if (Status s = writeText(*options.report / file, text); !s) {
        std::cerr << s.error().message << "\n";
        return 1;
      }
    std::cerr << "faceeval: wrote " << (*options.report / "face_detection.md").string() << " and .csv\n";
  }
  return 0;
}

}  // namespace facelight::faceeval
