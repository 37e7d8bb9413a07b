#pragma once
// GLSL ES 3.00 twin of tonemap::applyPixel (tonemap.hpp). Three pieces, so the renderer can either draw a full-screen
// pass or paste the function into its own fragment shader:
//   kReinhardGlslFunction    `vec3 facelightReinhard(vec3 hdr)` + its uniforms (uTmScale, uTmInvWhite2, uTmSrgb)
//   kFullscreenVertexShader  a full-screen triangle from gl_VertexID (no vertex buffer), passes vUv
//   kReinhardFragmentShader  samples `uHdr` (RGBA16F/32F, texelFetch: no filtering needed) and tone maps it
// Uniform values come from tonemap::uniformsFor(): the log-average is a CPU (or previous-frame) statistic.
#include <string_view>

namespace facelight::tonemap {

inline constexpr std::string_view kReinhardGlslFunction = R"glsl(
uniform float uTmScale;      // a / Lw_avg
uniform float uTmInvWhite2;  // 1 / L_white^2 (scaled); 0 = no white point (Reinhard 2002 eq. 3)
uniform int uTmSrgb;         // 1: apply the sRGB transfer function

float facelightSrgb(float c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

vec3 facelightReinhard(vec3 hdr) {
  // NaN anywhere: black. +Inf: white (tonemap.hpp).
  if (any(isnan(hdr))) return vec3(0.0);
  hdr = max(hdr, vec3(0.0));
  if (any(isinf(hdr))) return vec3(1.0);
  // Channels above 1e30: normalised by the largest (h * sc = hdr), so their weighted sum cannot overflow.
  float m = max(max(hdr.r, hdr.g), hdr.b);
  bool huge = m > 1.0e30;
  vec3 h = huge ? hdr / m : hdr;
  float sc = huge ? m : 1.0;
  float lw = dot(h, vec3(0.2126, 0.7152, 0.0722));
  if (!(lw > 0.0)) return vec3(0.0);
  // L = uTmScale * sc * lw; above 1e30 eq. 4 is 1 in float, and an L beyond float's range would be inf/inf = NaN.
  float t = uTmScale * lw;
  float ld = 1.0;
  if (!(t > 0.0 && sc > 1.0e30 / t)) {
    float l = t * sc;
    ld = clamp(l * (1.0 + l * uTmInvWhite2) / (1.0 + l), 0.0, 1.0);
  }
  vec3 c = min(h * (ld / lw), vec3(1.0));
  if (uTmSrgb == 1) c = vec3(facelightSrgb(c.r), facelightSrgb(c.g), facelightSrgb(c.b));
  return c;
}
)glsl";

inline constexpr std::string_view kFullscreenVertexShader = R"glsl(#version 300 es
out vec2 vUv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  vUv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)glsl";

/// Header of the full-screen fragment shader; kReinhardGlslFunction and kReinhardFragmentMain follow it.
inline constexpr std::string_view kReinhardFragmentHeader = R"glsl(#version 300 es
precision highp float;
precision highp int;
uniform highp sampler2D uHdr;
in vec2 vUv;
out vec4 fragColor;
)glsl";

inline constexpr std::string_view kReinhardFragmentMain = R"glsl(
void main() {
  fragColor = vec4(facelightReinhard(texelFetch(uHdr, ivec2(gl_FragCoord.xy), 0).rgb), 1.0);
}
)glsl";

}  // namespace facelight::tonemap
