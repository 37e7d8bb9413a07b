#pragma once
// Procedural site models (so the product shows something without downloads) and the primitives the transfer
// tests use as closed-form scenes. Model frame: metres, z up, base on z = 0; deterministic for a given seed.
#include <array>
#include <cstdint>

#include "facelight/render/mesh.hpp"

namespace facelight::mesh {

// ---- primitives ---------------------------------------------------------------------------------------
/// A flat-shaded hexahedron from its 8 corners: bottom face c[0..3] and top face c[4..7], both counter-clockwise
/// seen from above, c[i+4] above c[i]. Normals face outwards when the corners are given in that order.
[[nodiscard]] Mesh hexahedron(const std::array<Vec3f, 8>& c);
/// An axis-aligned box from its two corners.
[[nodiscard]] Mesh box(const Vec3f& lo, const Vec3f& hi);
/// A rectangle in the plane z = `z` spanning [x0,x1]×[y0,y1], normal +z, split into `n`×`n` cells.
[[nodiscard]] Mesh groundGrid(float x0, float x1, float y0, float y1, float z, int n);
/// A vertical rectangle in the plane x = `x`, spanning y ∈ [y0,y1] and z ∈ [z0,z1], normal −x (facing the origin
/// side when x > 0).
[[nodiscard]] Mesh wallQuad(float x, float y0, float y1, float z0, float z1);
/// An open cylinder tube around the z axis (no caps), radius r, z ∈ [z0, z1], normals pointing inwards.
[[nodiscard]] Mesh cylinderTube(float r, float z0, float z1, int segments);

// ---- site models ------------------------------------------------------------------------------------
struct ColumnDrumParams {
  float radius = 0.40f;       ///< metres, to the ridges
  float height = 0.60f;       ///< metres
  int flutes = 20;            ///< Doric: 20
  float fluteDepth = 0.025f;  ///< metres
  int segmentsPerFlute = 6;
  int rings = 6;  ///< vertical subdivisions (per-vertex transfer needs vertices to shade)
};
/// A fluted column drum standing on z = 0, with flat top and bottom.
[[nodiscard]] Mesh columnDrum(const ColumnDrumParams& p = {});

struct ArchParams {
  float span = 1.6f;           ///< metres, clear opening between the piers
  float pierWidth = 0.45f;     ///< metres
  float pierHeight = 1.4f;     ///< metres, to the springing line
  float depth = 0.5f;          ///< metres, thickness of the arch (along y)
  float ringThickness = 0.4f;  ///< metres, radial depth of the voussoirs
  int voussoirs = 11;          ///< odd: there is a keystone
  float joint = 0.01f;         ///< metres, gap between voussoirs
};
/// A semicircular arch of voussoirs on two piers, in the x–z plane, centred on x = 0.
[[nodiscard]] Mesh arch(const ArchParams& p = {});

struct WallParams {
  float length = 3.0f;     ///< metres, along x
  float height = 1.1f;     ///< metres
  float thickness = 0.5f;  ///< metres, along y
  int courses = 5;
  float blockLength = 0.6f;  ///< metres, nominal
  float joint = 0.015f;      ///< metres
  float jitter = 0.02f;      ///< metres, random irregularity of the blocks
  std::uint64_t seed = 1;
  float ruin = 0.5f;  ///< 0..1: how much of the top courses has fallen (a ruined, stepped top)
};
/// A stretch of ashlar wall: staggered courses of slightly irregular blocks, centred on x = 0, y = 0.
[[nodiscard]] Mesh wallStretch(const WallParams& p = {});

/// A grey card as a photographer lays it on the ground: a thin square box of edge `size_m` (metres, along x and y,
/// centred on x = 0, y = 0) and `thickness_m`, base on z = 0, of a uniform neutral `albedo` (0.18: 18 % grey). Its
/// top is split into 4 x 4 cells (per-vertex transfer needs vertices to shade), the sides and the bottom are one quad
/// each, hard edges. Sizes below 0.1 mm are raised to it; the albedo is clamped to [0, 1]. Named "grey_card".
[[nodiscard]] Mesh greyCard(float size_m, float thickness_m = 0.004f, float albedo = 0.18f);

}  // namespace facelight::mesh
