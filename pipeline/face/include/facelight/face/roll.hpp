#pragma once
// Head roll from the two eye positions, exactly as the thesis writes it (Koc 2011, §3.1.2, Eq. 3.1).
#include "facelight/core/conventions.hpp"

namespace facelight::face {

/// Eq. 3.1 (Koc 2011): β = atan2(P_Ry − P_Ly, P_Rx − P_Lx)   if P_Rx > P_Cx and P_Lx < P_Cx,
///                     β = atan2(P_Ly − P_Ry, P_Lx − P_Rx)   if P_Rx < P_Cx and P_Lx > P_Cx,
///                     β = 0                                 otherwise (both eyes on one side of the centre, or on it).
/// P_R, P_L: the two eye centres as the eye cascade reports them ("right" and "left"); P_C: the centre of the face
/// box. All in image pixels (y down), so a positive β turns the eye line clockwise on the screen. Radians.
[[nodiscard]] double thesisRoll(const Vec2& rightEye, const Vec2& leftEye, const Vec2& faceCentre);

}  // namespace facelight::face
