#pragma once
// The Reinhard shader twin (tonemap_glsl.hpp) drawn on the current GLES 3 context (the caller's surfaceless output):
// one full-screen pass from an RGBA32F texture into a float (or RGBA8) target, read back. Shared by tonemap_gles_test
// and the stability suite (tests/stability/tonemap_rows.cpp).
#include <GLES3/gl3.h>

#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/render/tonemap.hpp"
#include "facelight/render/tonemap_glsl.hpp"

namespace facelight::tonemap::testing {

/// RAII for a GL object name.
struct GlName {
  GLuint id = 0;
  void (*deleter)(GLuint) = nullptr;
  GlName(GLuint i, void (*d)(GLuint)) : id(i), deleter(d) {}
  ~GlName() {
    if (id != 0 && deleter != nullptr) deleter(id);
  }
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
};

inline GLuint compileShader(GLenum type, const std::string& src, std::string& log) {
  const GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char buf[4096];
    glGetShaderInfoLog(s, sizeof buf, nullptr, buf);
    log = buf;
    glDeleteShader(s);
    return 0;
  }
  return s;
}

/// True when the context can render into RGBA32F (GL_EXT_color_buffer_float).
inline bool hasFloatTarget() {
  const auto* ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  return ext != nullptr && std::string(ext).find("GL_EXT_color_buffer_float") != std::string::npos;
}

/// `rgb` (w×h interleaved RGB floats, bottom row first as GL reads it) through kReinhardFragment* with uniforms `u`;
/// returns RGBA floats (RGBA8 targets scaled to [0, 1]).
inline Result<std::vector<float>> drawReinhardShader(const std::vector<float>& rgb, int w, int h,
                                                     const ReinhardUniforms& u, bool floatTarget) {
  std::string log;
  GlName vs(compileShader(GL_VERTEX_SHADER, std::string(kFullscreenVertexShader), log),
            [](GLuint s) { glDeleteShader(s); });
  if (vs.id == 0) return makeError("vertex shader: " + log);
  GlName fs(compileShader(GL_FRAGMENT_SHADER,
                          std::string(kReinhardFragmentHeader) + std::string(kReinhardGlslFunction) +
                              std::string(kReinhardFragmentMain),
                          log),
            [](GLuint s) { glDeleteShader(s); });
  if (fs.id == 0) return makeError("fragment shader: " + log);
  GlName prog(glCreateProgram(), [](GLuint p) { glDeleteProgram(p); });
  glAttachShader(prog.id, vs.id);
  glAttachShader(prog.id, fs.id);
  glLinkProgram(prog.id);
  GLint linked = 0;
  glGetProgramiv(prog.id, GL_LINK_STATUS, &linked);
  if (linked != GL_TRUE) return makeError("the Reinhard program does not link");

  std::vector<float> rgba;
  rgba.reserve(rgb.size() / 3 * 4);
  for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) rgba.insert(rgba.end(), {rgb[i], rgb[i + 1], rgb[i + 2], 1.0f});
  auto deleteTexture = [](GLuint t) { glDeleteTextures(1, &t); };
  GLuint id = 0;
  glGenTextures(1, &id);
  GlName input(id, deleteTexture);
  glBindTexture(GL_TEXTURE_2D, input.id);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, rgba.data());
  glGenTextures(1, &id);
  GlName target(id, deleteTexture);
  glBindTexture(GL_TEXTURE_2D, target.id);
  glTexImage2D(GL_TEXTURE_2D, 0, floatTarget ? GL_RGBA32F : GL_RGBA8, w, h, 0, GL_RGBA,
               floatTarget ? GL_FLOAT : GL_UNSIGNED_BYTE, nullptr);
  glGenFramebuffers(1, &id);
  GlName fbo(id, [](GLuint f) { glDeleteFramebuffers(1, &f); });
  glBindFramebuffer(GL_FRAMEBUFFER, fbo.id);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target.id, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) return makeError("framebuffer incomplete");
  glGenVertexArrays(1, &id);
  GlName vao(id, [](GLuint v) { glDeleteVertexArrays(1, &v); });

  glViewport(0, 0, w, h);
  glUseProgram(prog.id);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, input.id);
  glUniform1i(glGetUniformLocation(prog.id, "uHdr"), 0);
  glUniform1f(glGetUniformLocation(prog.id, "uTmScale"), u.scale);
  glUniform1f(glGetUniformLocation(prog.id, "uTmInvWhite2"), u.invWhite2);
  glUniform1i(glGetUniformLocation(prog.id, "uTmSrgb"), u.encodeSrgb ? 1 : 0);
  glBindVertexArray(vao.id);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  std::vector<float> out(4 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  if (floatTarget) {
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, out.data());
  } else {
    std::vector<unsigned char> bytes(out.size());
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, bytes.data());
    for (std::size_t i = 0; i < bytes.size(); ++i) out[i] = bytes[i] / 255.0f;
  }
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) return makeError("GL error " + std::to_string(e));
  return out;
}

}  // namespace facelight::tonemap::testing
