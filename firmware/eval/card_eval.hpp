#pragma once
// facelight-eval session, the back half's photometric rows (issue 28): the virtual grey card the unit draws against
// the real one the simulator rendered (its own ray caster, not the unit's renderer), in the same drawn frames; the
// shadow catcher's ratio and the drawn light against the truth's.
//
// A card pair is measured on a drawn back frame when the marker is in view (the truth's pose) and found (the log), and
// both cards' inner halves (the central 50 % square of each, projected by the TRUE pose and the back camera's
// intrinsics: the drawn card stands at the unit's own pose estimate, and the inner half leaves a quarter of the card
// for its error) lie inside the frame with at least 30 pixels each. The mean of each patch's codes is linearised by the
// back camera's encoding (truth.json cameras.back.gamma); exposure error = log2(Y_virtual / Y_real) of Rec. 709
// luminance, colour error = CIEDE2000 between the two linear colours' CIELAB (linear sRGB primaries, white = full
// scale). Pure but for reading the drawn images.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "session_eval.hpp"

namespace facelight::eval {

struct GreyCardSpot {
  Vec2 centre_m{0, 0};  ///< marker frame, on the ground
  double size_m = 0.2;
  double yaw = 0;  ///< radians
  Vec3 albedo{0.18, 0.18, 0.18};
};
struct GreyCardSetup {
  std::optional<GreyCardSpot> real, virtualCard;
  tracking::CameraIntrinsics back;  ///< truth.json cameras.back
  double gamma = 2.2;               ///< the back camera's encoding
};
/// truth.json's grey_cards and cameras.back. No grey_cards: both spots empty (a session made before format 5).
/// Errors: a malformed key, named.
[[nodiscard]] Result<GreyCardSetup> parseGreyCardSetup(const std::string& truthJson, const std::string& name);
/// The same from truth.json's `cameras` and `grey_cards` values (SessionTruth keeps them; null: absent).
[[nodiscard]] Result<GreyCardSetup> parseGreyCardSetup(const nlohmann::json& cameras, const nlohmann::json& greyCards,
                                                       const std::string& name);

/// The inner half of a card, projected: the polygon in pixels, or none (behind the camera, outside the frame).
[[nodiscard]] std::optional<std::vector<Vec2>> cardPatch(const GreyCardSpot& card, const Iso3& T_cam_marker,
                                                         const tracking::CameraIntrinsics& camera);

/// The card pairs on the drawn images (`drawn`: the surfaceless output's folder). `every`: one frame in so many.
[[nodiscard]] CardResult measureGreyCards(const SessionTruth& truth, const SessionEvaluation& e, const SessionLog& log,
                                          const GreyCardSetup& setup, const std::filesystem::path& drawn,
                                          int every = 1);

/// One row per measured card pair: t_s, motion, weather, display, the two patches' linear RGB, the errors.
[[nodiscard]] std::string greyCardCsv(const CardResult& r, const SessionTruth& truth);

/// The shadow catcher and the drawn light against the truth (BackLightResult).
[[nodiscard]] BackLightResult measureBackLight(const SessionEvaluation& e);

}  // namespace facelight::eval
