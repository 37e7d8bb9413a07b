#pragma once
// Where a find stands: a small TOML beside its asset (find.toml), the find's pose in the marker layout's frame
// (metres, z up, the layout's ground z = 0), and the checks that say — with the fix — when the placed find ends up
// below the ground, lying on its side, or implausibly sized for its unit. facelightd's --find takes these (the
// loader API is loadFind; the daemon's wiring is not here).
//
//   name = "amphora 12"                  # optional; default: the asset's name
//   asset = "find.flprt"                 # required; relative to the TOML's folder
//   [pose]                               # optional; default: identity
//   translation_m = [1.20, -0.35, 0.0]   # the model frame's origin in the layout frame, metres
//   rotation_rpy_deg = [0, 0, 90]        # roll, pitch, yaw in degrees: R = Rz(yaw)·Ry(pitch)·Rx(roll) (rotations
//                                        # about the layout's fixed x, then y, then z; the marker layout's own
//                                        # convention, pipeline/tracking's rotation_rpy_deg)
//   # quaternion_wxyz = [1, 0, 0, 0]     # instead of rotation_rpy_deg (normalised; not both)
//   scale = 1.0                          # uniform, > 0
//
// A model frame (the asset's) is metres, z up, the find's base on z = 0 (facelight-bake puts a scan's there).
// Unknown keys are refused with their line (a typo must not silently leave the find at the origin).
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/prt_asset.hpp"

namespace facelight::prt {

struct FindPlacement {
  std::string name;             ///< empty: the asset's name
  std::filesystem::path asset;  ///< resolved against the TOML's folder
  Vec3 translation_m = Vec3::Zero();
  Quat rotation = Quat::Identity();
  double scale = 1.0;
  /// T_layout_model as a similarity: x_layout = R·(scale·x_model) + t.
  [[nodiscard]] Eigen::Affine3d transform() const;
};

/// Parses the TOML text; `source` names it in messages, `baseDir` resolves a relative asset path. Pure.
[[nodiscard]] Result<FindPlacement> parsePlacement(std::string_view toml, std::string_view source,
                                                   const std::filesystem::path& baseDir = {});
/// Reads and parses PATH (the asset resolved against PATH's folder).
[[nodiscard]] Result<FindPlacement> readPlacement(const std::filesystem::path& path);
/// The TOML for a placement (a template facelight-bake writes beside a new asset). The asset is written as given.
[[nodiscard]] std::string placementToml(const FindPlacement& p);

struct PlacementIssue {
  enum class Kind { BelowGround, OnItsSide, LongestAxisHorizontal, TooLarge, TooSmall };
  Kind kind;
  std::string message;  ///< what is wrong and the fix, one line
};

/// The checks, on the asset's mesh placed by `p` (an empty result: nothing to say):
///   BelowGround            the lowest placed point is more than 1 cm below z = 0 (the fix: the z to raise it by)
///   OnItsSide              the model's up axis (+z) is tilted more than 30° from the layout's z by the rotation
///   LongestAxisHorizontal  the model itself is more than 1.2 times as long along its y as along its x and its z:
///                          what a y-up file read as z-up (or the reverse) looks like (re-bake with the other --up);
///                          a flat square (a grey card, a tile) is not
///   TooLarge / TooSmall    the placed find's largest extent is above 50 m or below 5 mm (the unit it was probably in)
[[nodiscard]] std::vector<PlacementIssue> checkPlacement(const FindPlacement& p, const mesh::Mesh& model);

/// What the daemon takes for one find: the placement, its asset (version 1 or 2) and what the checks said.
struct PlacedFind {
  FindPlacement placement;
  PrtAsset asset;
  std::vector<PlacementIssue> issues;
};
/// Reads the TOML, then its asset, then checks; an error names the TOML or the asset.
[[nodiscard]] Result<PlacedFind> loadFind(const std::filesystem::path& toml);

}  // namespace facelight::prt
