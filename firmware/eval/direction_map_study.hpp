#pragma once
// The direction map (light::DirectionMap) measured within the leave-subjects-out protocol, and learnt for a model of
// every subject (docs/face-model.md, "The direction map").
//
// The map corrects what a face model bends the same way for every face it reads; it is the model's own (a map
// learnt under other models mends less), so subject s's map must be learnt from other subjects' estimates made by
// a model like s's own, yet holding neither s nor them: the models of the pairs {s, t}. A round-robin schedule
// (the circle method: every pair of subjects in one fold exactly once over n − 1 rounds, n even) gives all of them
// in n − 1 runs of pair folds. Subject s's map is learnt from each other subject t read by the model without {s, t},
// and applied to s's estimates by the model without s (the usual leave-one-out run): nothing of s is in its map or
// its model.
//
// The same relation gives the map of a model of all n subjects (the shipped assets/face_model.flfm): learnt from
// each subject read by the model without it (the leave-one-out run itself).
#include <functional>
#include <vector>

#include "facelight/light/direction_map.hpp"
#include "yaleb_eval.hpp"

namespace facelight::eval {

/// How many rounds a round-robin over n subjects takes (n even: n − 1; n odd: n, one subject alone each round).
[[nodiscard]] std::size_t roundRobinRounds(std::size_t n);
/// Round `round` of it: subject → fold, each fold a pair of subjects (n odd: the subject without a partner alone).
[[nodiscard]] std::vector<std::size_t> roundRobinFolds(std::size_t n, std::size_t round);

/// The map learnt from `images` (each in the head frame it was read with; failures left out).
[[nodiscard]] Result<light::DirectionMap> learnDirectionMap(const std::vector<const ImageResult*>& images,
                                                            const light::DirectionMapSettings& settings);
/// `r` with its estimate mapped by `map` in the head frame it was read with, the error and time recomputed (the
/// map's own time in stageMs["map"]). A failed image stays as it is.
[[nodiscard]] ImageResult mapImage(const ImageResult& r, const light::DirectionMap& map);

struct DirectionMapStudy {
  ConfigResult mapped;                   ///< the base run, each subject's estimates through its nested map
  std::vector<double> correction_deg;    ///< per image mapped: the angle it was turned by
  std::vector<std::size_t> pairsLearnt;  ///< per subject: the pairs its map was learnt from
  std::size_t rounds = 0, pairModels = 0;
};

/// The nested map of every subject applied to `base` (a run of `config` with one fold per subject). Runs `config`
/// once per round of pair folds (progress: round done, rounds) and restores the folds. Error when the folds are not
/// one per subject, a round fails, or a subject's map cannot be learnt.
[[nodiscard]] Result<DirectionMapStudy> nestedDirectionMap(
    YaleEvaluation& ev, const EstimatorConfig& config, const ConfigResult& base,
    const light::DirectionMapSettings& settings, const UserShapeSettings* userShape, const UserFaceSettings* userFace,
    const std::function<void(std::size_t, std::size_t)>& progress);

}  // namespace facelight::eval
