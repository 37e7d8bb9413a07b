// The GLSL ES 3.00 twin of the Reinhard operator, compiled and run on Mesa llvmpipe through EGL surfaceless
// (render/output's SurfacelessOutput), against the CPU twin tonemap::applyPixel, pixel by pixel. Skips when no
// surfaceless GLES 3 context can be created (no Mesa), and says why.
#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "facelight/render/output.hpp"
#include "facelight/render/tonemap.hpp"
#include "facelight/render/tonemap_glsl.hpp"

namespace facelight::tonemap {
namespace {

// RAII for GL object names.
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
void deleteTexture(GLuint t) { glDeleteTextures(1, &t); }
void deleteFramebuffer(GLuint f) { glDeleteFramebuffers(1, &f); }
void deleteVertexArray(GLuint v) { glDeleteVertexArrays(1, &v); }
void deleteShader(GLuint s) { glDeleteShader(s); }
void deleteProgram(GLuint p) { glDeleteProgram(p); }

GLuint compile(GLenum type, const std::string& src, std::string& log) {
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

TEST(ReinhardGles, ShaderMatchesCpuTwinOnLlvmpipe) {
  // The project's own surfaceless output owns the display and the current context (and keeps Mesa's driver
  // resident, so LeakSanitizer can still see what the driver holds at exit); the test draws into its own FBO.
  auto surface = output::SurfacelessOutput::create({8, 8, std::nullopt, false});
  if (!surface) GTEST_SKIP() << "no surfaceless GLES 3 context: " << surface.error().message;
  const std::string ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  const bool floatTarget = ext.find("GL_EXT_color_buffer_float") != std::string::npos;
  std::printf("GL_RENDERER %s, float render target %s\n", reinterpret_cast<const char*>(glGetString(GL_RENDERER)),
              floatTarget ? "yes" : "no (RGBA8, 1/255 tolerance)");

  // A 64x16 frame spanning 1e-6 … 1e6 with NaN, ±Inf, negative and black pixels.
  const int w = 64, h = 16;
  std::vector<float> rgb(3 * w * h), rgba(4 * w * h);
  for (int i = 0; i < w * h; ++i) {
    const double t = static_cast<double>(i) / (w * h - 1);
    const float l = static_cast<float>(std::pow(10.0, -6 + 12 * t));
    float c[3] = {l * (0.5f + 0.5f * std::sin(i * 0.1f)), l, l * (0.3f + 0.7f * (i % 7) / 6.0f)};
    if (i == 5) c[0] = NAN;
    if (i == 6) c[1] = INFINITY;
    if (i == 7) c[2] = -2.0f;
    if (i == 8) c[0] = c[1] = c[2] = 0.0f;
    if (i == 9) c[0] = -INFINITY;
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = rgba[4 * i + k] = c[k];
    rgba[4 * i + 3] = 1.0f;
  }
  const HdrImageView img{rgb.data(), w, h, 3 * static_cast<std::size_t>(w)};
  auto stats = measure(img);
  ASSERT_TRUE(stats.ok());

  std::string log;
  GlName vs(compile(GL_VERTEX_SHADER, std::string(kFullscreenVertexShader), log), deleteShader);
  ASSERT_NE(vs.id, 0u) << log;
  GlName fs(compile(GL_FRAGMENT_SHADER,
                    std::string(kReinhardFragmentHeader) + std::string(kReinhardGlslFunction) +
                        std::string(kReinhardFragmentMain),
                    log),
            deleteShader);
  ASSERT_NE(fs.id, 0u) << log;
  GlName prog(glCreateProgram(), deleteProgram);
  glAttachShader(prog.id, vs.id);
  glAttachShader(prog.id, fs.id);
  glLinkProgram(prog.id);
  GLint linked = 0;
  glGetProgramiv(prog.id, GL_LINK_STATUS, &linked);
  ASSERT_EQ(linked, GL_TRUE);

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
  GlName fbo(id, deleteFramebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo.id);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target.id, 0);
  ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), static_cast<GLenum>(GL_FRAMEBUFFER_COMPLETE));
  glGenVertexArrays(1, &id);
  GlName vao(id, deleteVertexArray);

  for (bool srgb : {false, true}) {
    ReinhardParams params;
    params.encodeSrgb = srgb;
    auto u = uniformsFor(*stats, params);
    ASSERT_TRUE(u.ok());
    glViewport(0, 0, w, h);
    glUseProgram(prog.id);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, input.id);
    glUniform1i(glGetUniformLocation(prog.id, "uHdr"), 0);
    glUniform1f(glGetUniformLocation(prog.id, "uTmScale"), u->scale);
    glUniform1f(glGetUniformLocation(prog.id, "uTmInvWhite2"), u->invWhite2);
    glUniform1i(glGetUniformLocation(prog.id, "uTmSrgb"), srgb ? 1 : 0);
    glBindVertexArray(vao.id);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    std::vector<float> gpu(4 * w * h);
    if (floatTarget) {
      glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, gpu.data());
    } else {
      std::vector<unsigned char> bytes(4 * w * h);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, bytes.data());
      for (std::size_t i = 0; i < bytes.size(); ++i) gpu[i] = bytes[i] / 255.0f;
    }
    ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    const float tol = floatTarget ? (srgb ? 2e-5f : 2e-6f) : 0.6f / 255.0f;
    double worst = 0;
    for (int i = 0; i < w * h; ++i) {
      const Vec3f cpu = applyPixel(Vec3f(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]), *u);
      for (int k = 0; k < 3; ++k) {
        const float g = gpu[4 * i + k];
        ASSERT_TRUE(std::isfinite(g)) << "pixel " << i;
        worst = std::max(worst, static_cast<double>(std::abs(g - cpu[k])));
        EXPECT_NEAR(g, cpu[k], tol) << "pixel " << i << " channel " << k << " srgb " << srgb;
      }
    }
    std::printf("sRGB %d: max |GPU - CPU| = %.3g\n", srgb ? 1 : 0, worst);
  }
}

}  // namespace
}  // namespace facelight::tonemap
