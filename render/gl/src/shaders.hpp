#pragma once
// GLSL ES 3.00 sources of the renderer (private to render/gl). The CPU twins: prt::shade() for the vertex
// transfer, the Reinhard and sRGB formulas in renderer.cpp's comments for the fragment stage.
namespace facelight::gl::shaders {

inline constexpr const char* kHeader = R"(#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DShadow;
)";

// Full-screen triangle; the camera picture, converted per format (BT.601 limited range for YUV).
inline constexpr const char* kBackgroundVs = R"(
out vec2 v_uv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  v_uv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";
inline constexpr const char* kBackgroundFs = R"(
uniform int u_format;  // 0 colour, 1 RGB, 2 BGR, 3 gray, 4 YUYV, 5 NV12
uniform vec3 u_colour;
uniform sampler2D u_tex0;
uniform sampler2D u_tex1;
uniform ivec2 u_size;
in vec2 v_uv;
out vec4 o_colour;
vec3 yuv(float y, float u, float v) {
  y = 1.164383 * (y - 16.0 / 255.0);
  u -= 128.0 / 255.0;
  v -= 128.0 / 255.0;
  return vec3(y + 1.596027 * v, y - 0.391762 * u - 0.812968 * v, y + 2.017232 * u);
}
void main() {
  ivec2 px = clamp(ivec2(vec2(v_uv.x, 1.0 - v_uv.y) * vec2(u_size)), ivec2(0), u_size - 1);
  vec3 c;
  if (u_format == 0) c = u_colour;
  else if (u_format == 1) c = texelFetch(u_tex0, px, 0).rgb;
  else if (u_format == 2) c = texelFetch(u_tex0, px, 0).bgr;
  else if (u_format == 3) c = vec3(texelFetch(u_tex0, px, 0).r);
  else if (u_format == 4) {
    vec4 t = texelFetch(u_tex0, ivec2(px.x / 2, px.y), 0);  // Y0 U Y1 V
    c = yuv((px.x & 1) == 0 ? t.r : t.b, t.g, t.a);
  } else {
    vec2 uv = texelFetch(u_tex1, px / 2, 0).rg;
    c = yuv(texelFetch(u_tex0, px, 0).r, uv.r, uv.g);
  }
  o_colour = vec4(clamp(c, 0.0, 1.0), 1.0);
}
)";

// Object vertex shader: transfer · lighting per colour (or plain Lambert ambient).
inline constexpr const char* kObjectVs = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
#ifdef SURFACE_ALBEDO
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec3 a_colour;
uniform int u_albedoSource;  // 0 the uniform albedo, 1 the vertex colours, 2 the texture (sampled per fragment)
out vec2 v_uv;
out vec3 v_albedo;  // the vertex colour or the uniform albedo (unused with the texture)
#endif
uniform mat4 u_model;
uniform mat4 u_viewProj;
uniform vec3 u_albedo;
#ifdef LAMBERT
uniform vec3 u_ambient;  // radiance the DC sky gives a white surface
#else
uniform sampler2D u_transfer;  // RGBA32F, texels [vertex][channel][ceil(n/4)]
uniform int u_texWidth;
uniform int u_channels;        // 1: albedo applied here; 3: included in the transfer
uniform int u_texelsPerChannel;
uniform int u_texelsUsed;      // bands of this scene: ceil((L+1)^2 / 4)
uniform vec4 u_light[63];      // [channel][21] object-frame sky radiance SH, zero-padded
#endif
out vec3 v_sky;
out vec3 v_normalW;
out vec3 v_posW;
#ifndef LAMBERT
vec4 transferTexel(int i) { return texelFetch(u_transfer, ivec2(i % u_texWidth, i / u_texWidth), 0); }
#endif
void main() {
  vec4 pw = u_model * vec4(a_position, 1.0);
  v_posW = pw.xyz;
  v_normalW = mat3(u_model) * a_normal;
#ifdef SURFACE_ALBEDO
  v_uv = a_uv;
  v_albedo = u_albedoSource == 1 ? a_colour : u_albedo;
#endif
#if defined(LAMBERT) && defined(SURFACE_ALBEDO)
  v_sky = u_ambient;  // the fragment multiplies its albedo
#elif defined(LAMBERT)
  v_sky = u_albedo * u_ambient;
#else
  int base = gl_VertexID * u_channels * u_texelsPerChannel;
  vec3 acc = vec3(0.0);
  if (u_channels == 1) {
    for (int k = 0; k < u_texelsUsed; ++k) {
      vec4 t = transferTexel(base + k);
      acc += vec3(dot(t, u_light[k]), dot(t, u_light[21 + k]), dot(t, u_light[42 + k]));
    }
#ifndef SURFACE_ALBEDO
    acc *= u_albedo;  // with a surface albedo the fragment multiplies it (u_skyTimesAlbedo)
#endif
  } else {
    for (int c = 0; c < 3; ++c) {
      float s = 0.0;
      for (int k = 0; k < u_texelsUsed; ++k) s += dot(transferTexel(base + c * u_texelsPerChannel + k), u_light[c * 21 + k]);
      acc[c] = s;
    }
  }
  v_sky = acc;
#endif
  gl_Position = u_viewProj * pw;
}
)";

// Sun visibility from the shadow map (3×3 PCF of hardware comparisons), shared by the object and the ground.
inline constexpr const char* kSunVisibility = R"(
uniform sampler2DShadow u_shadowMap;
uniform mat4 u_lightViewProj;
uniform int u_shadowsOn;
uniform float u_shadowTexel;
uniform float u_normalOffset;
float sunVisibility(vec3 p, vec3 n) {
  if (u_shadowsOn == 0) return 1.0;
  vec4 lc = u_lightViewProj * vec4(p + n * u_normalOffset, 1.0);
  vec3 s = lc.xyz / lc.w * 0.5 + 0.5;
  if (s.x < 0.0 || s.x > 1.0 || s.y < 0.0 || s.y > 1.0 || s.z > 1.0) return 1.0;
  float v = 0.0;
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) v += texture(u_shadowMap, vec3(s.xy + vec2(i, j) * u_shadowTexel, s.z - 2e-4));
  return v / 9.0;
}
)";

// SURFACE_ALBEDO (a scan's colour: texture, vertex colours, or 3-channel transfer without the receiver's albedo):
// the albedo per fragment — the texture (GL_SRGB8, mipmapped: the sampler returns linear light) at v_uv, or the
// interpolated vertex colour / uniform albedo — multiplies the sky's radiance where the transfer left it out
// (u_skyTimesAlbedo) and the sun's. Without it the source is the procedural models' as it always was.
inline constexpr const char* kObjectFs = R"(
uniform vec3 u_albedo;
uniform int u_sunOn;
uniform vec3 u_sunDir;
uniform vec3 u_sunE;
#ifdef SURFACE_ALBEDO
uniform int u_albedoSource;
uniform int u_skyTimesAlbedo;
uniform sampler2D u_albedoTex;
in vec2 v_uv;
in vec3 v_albedo;
#define ALBEDO albedo
#else
#define ALBEDO u_albedo
#endif
in vec3 v_sky;
in vec3 v_normalW;
in vec3 v_posW;
out vec4 o_colour;
// The back camera's own mapping (renderer.hpp CameraMapping; cameraDisplay() is the CPU twin): exposure and white
// balance to the sensor's signal, clipped, then its encoding.
uniform int u_camOn;
uniform float u_camScale;
uniform vec3 u_camWb;
uniform int u_camSrgb;
uniform float u_camInvGamma;
vec3 facelightCamera(vec3 L) {
  if (any(isnan(L))) return vec3(0.0);
  vec3 s = clamp(u_camScale * u_camWb * max(L, vec3(0.0)), 0.0, 1.0);
  if (u_camSrgb == 1) return vec3(facelightSrgb(s.r), facelightSrgb(s.g), facelightSrgb(s.b));
  return pow(s, vec3(u_camInvGamma));
}
void main() {
  vec3 n = normalize(v_normalW);
  vec3 L = max(v_sky, vec3(0.0));  // clamp SH ringing (numerics.md §2 pitfalls)
#ifdef SURFACE_ALBEDO
  vec3 albedo = u_albedoSource == 2 ? texture(u_albedoTex, v_uv).rgb : v_albedo;
  if (u_skyTimesAlbedo != 0) L *= albedo;
#endif
  if (u_sunOn != 0) {
    float ndl = max(dot(n, u_sunDir), 0.0);
    if (ndl > 0.0) L += ALBEDO * (1.0 / 3.14159265358979) * u_sunE * ndl * sunVisibility(v_posW, n);
  }
  // Reinhard et al. 2002 eq. 2 and 4 on the luminance, then sRGB: render/tonemap's GLSL twin of its CPU operator
  // (tonemap_glsl.hpp, pasted in before this source), so there is one tone-mapping formula in the project.
  // With the camera's mapping (a photometric back camera) the find is exposed as the picture behind it was.
  o_colour = vec4(u_camOn != 0 ? facelightCamera(L) : facelightReinhard(L), 1.0);
}
)";

inline constexpr const char* kGroundVs = R"(
layout(location = 0) in vec3 a_position;
uniform mat4 u_viewProj;
out vec3 v_posW;
void main() {
  v_posW = a_position;
  gl_Position = u_viewProj * vec4(a_position, 1.0);
}
)";
inline constexpr const char* kGroundFs = R"(
uniform float u_sunCosE;  // luminance of E_sun · cos θ on the ground
uniform float u_skyE;     // luminance of the sky irradiance on the ground
uniform float u_ratioExponent;  // the picture's encoding: 1/γ (renderer.hpp shadowRatioExponent)
in vec3 v_posW;
out vec4 o_colour;
void main() {
  float v = sunVisibility(v_posW, vec3(0.0, 0.0, 1.0));
  float total = u_sunCosE + u_skyE;
  float ratio = total > 0.0 ? (u_sunCosE * v + u_skyE) / total : 1.0;
  o_colour = vec4(vec3(pow(ratio, u_ratioExponent)), 1.0);  // multiplied into the display-referred picture
}
)";

inline constexpr const char* kDepthVs = R"(
layout(location = 0) in vec3 a_position;
uniform mat4 u_lightViewProjModel;
void main() { gl_Position = u_lightViewProjModel * vec4(a_position, 1.0); }
)";
inline constexpr const char* kDepthFs = R"(
void main() {}
)";
inline constexpr const char* kFeedbackFs = R"(
out vec4 o_colour;
void main() { o_colour = vec4(0.0); }
)";

}  // namespace facelight::gl::shaders
