#include "direction_map_study.hpp"

#include <algorithm>
#include <chrono>
#include <map>

namespace facelight::eval {

std::size_t roundRobinRounds(std::size_t n) { return n < 2 ? 0 : (n % 2 == 0 ? n - 1 : n); }

std::vector<std::size_t> roundRobinFolds(std::size_t n, std::size_t round) {
  // The circle method over m = n (even) or n + 1 (odd: the last place is a bye): place m − 1 stays, the others turn
  // by one place a round. Round r pairs m − 1 with r, and r + i with r − i (mod m − 1) for i = 1 … m/2 − 1.
  const std::size_t m = n % 2 == 0 ? n : n + 1, ring = m - 1;
  std::vector<std::size_t> fold(n, 0);
  std::size_t next = 0;
  auto pair = [&](std::size_t a, std::size_t b) {
    const std::size_t f = next++;
    if (a < n) fold[a] = f;
    if (b < n) fold[b] = f;
  };
  pair(m - 1, round % ring);
  for (std::size_t i = 1; i < m / 2; ++i) pair((round + i) % ring, (round + ring - i) % ring);
  // With a bye the numbering can leave fold 0 to the bye alone: renumber the folds in the order first used.
  std::map<std::size_t, std::size_t> renumber;
  for (std::size_t& f : fold) f = renumber.try_emplace(f, renumber.size()).first->second;
  return fold;
}

Result<light::DirectionMap> learnDirectionMap(const std::vector<const ImageResult*>& images,
                                              const light::DirectionMapSettings& settings) {
  std::vector<light::DirectionPair> pairs;
  for (const ImageResult* r : images) {
    if (r->failed) continue;
    const Quat q = r->readPose.normalized();
    pairs.push_back({q.inverse() * r->estimate, q.inverse() * r->truth});
  }
  return light::DirectionMap::fit(pairs, settings);
}

ImageResult mapImage(const ImageResult& r, const light::DirectionMap& map) {
  ImageResult out = r;
  if (r.failed) return out;
  const auto t0 = std::chrono::steady_clock::now();
  out.estimate = light::mapCameraDirection(map, r.estimate, r.readPose);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  out.stageMs["map"] += ms;
  out.ms += ms;
  out.error_deg = radToDeg(angleBetween(out.estimate, out.truth));
  return out;
}

Result<DirectionMapStudy> nestedDirectionMap(YaleEvaluation& ev, const EstimatorConfig& config,
                                             const ConfigResult& base, const light::DirectionMapSettings& settings,
                                             const UserShapeSettings* userShape, const UserFaceSettings* userFace,
                                             const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto& subjects = ev.dataset().subjects;
  const std::size_t n = subjects.size();
  const std::vector<std::size_t> original = ev.folds();
  if (!ev.leaveOneOut())
    return makeError(
        "the nested direction map reads each subject with the model without it alone: use one fold "
        "per subject");
  std::map<std::string, std::size_t> index;
  for (std::size_t s = 0; s < n; ++s) index[subjects[s].name] = s;
  // (t, p): subject t's images as read by the model without t and its partner p.
  std::map<std::pair<std::size_t, std::size_t>, std::vector<ImageResult>> byPair;
  DirectionMapStudy study;
  study.rounds = roundRobinRounds(n);
  for (std::size_t r = 0; r < study.rounds; ++r) {
    const std::vector<std::size_t> folds = roundRobinFolds(n, r);
    if (Status ok = ev.setFolds(folds); !ok) {
      (void)ev.setFolds(original);
      return makeError("round " + std::to_string(r) + ": " + ok.error().message);
    }
    ConfigResult run = ev.run(config, {}, nullptr, userShape, userFace);
    for (ImageResult& img : run.images) {
      const std::size_t t = index.at(img.subject);
      for (std::size_t p = 0; p < n; ++p) {
        if (p == t || folds[p] != folds[t]) continue;
        byPair[{t, p}].push_back(std::move(img));
        break;
      }
    }
    for (std::size_t f = 0; f < ev.foldDescriptions().size(); ++f)
      if (std::count(folds.begin(), folds.end(), f) == 2) ++study.pairModels;
    if (progress) progress(r + 1, study.rounds);
  }
  if (Status ok = ev.setFolds(original); !ok) return ok.error();
  std::vector<light::DirectionMap> maps(n);
  study.pairsLearnt.assign(n, 0);
  for (std::size_t s = 0; s < n; ++s) {
    std::vector<const ImageResult*> learn;
    for (std::size_t t = 0; t < n; ++t) {
      if (t == s) continue;
      const auto it = byPair.find({t, s});
      if (it == byPair.end()) return makeError(subjects[t].name + " was never read without " + subjects[s].name);
      for (const ImageResult& img : it->second) learn.push_back(&img);
    }
    auto m = learnDirectionMap(learn, settings);
    if (!m) return makeError(subjects[s].name + "'s map: " + m.error().message);
    for (const ImageResult* img : learn) study.pairsLearnt[s] += img->failed ? 0 : 1;
    maps[s] = std::move(*m);
  }
  study.mapped.config = base.config;
  study.mapped.config.name = base.config.name + "+map";
  study.mapped.config.knobs = "nested";
  for (const ImageResult& img : base.images) {
    const auto it = index.find(img.subject);
    if (it == index.end()) return makeError("the base run holds " + img.subject + ", not a subject of the data");
    ImageResult m = mapImage(img, maps[it->second]);
    if (!img.failed) study.correction_deg.push_back(radToDeg(angleBetween(m.estimate, img.estimate)));
    study.mapped.images.push_back(std::move(m));
  }
  return study;
}

}  // namespace facelight::eval
