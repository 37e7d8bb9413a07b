#include "gl_objects.hpp"

#include <cstdio>
#include <vector>

namespace facelight::gl::detail {

void deleteBuffer(GLuint n) { glDeleteBuffers(1, &n); }
void deleteTexture(GLuint n) { glDeleteTextures(1, &n); }
void deleteVertexArray(GLuint n) { glDeleteVertexArrays(1, &n); }
void deleteFramebuffer(GLuint n) { glDeleteFramebuffers(1, &n); }
void deleteProgram(GLuint n) { glDeleteProgram(n); }
void deleteTransformFeedback(GLuint n) { glDeleteTransformFeedbacks(1, &n); }
void deleteRenderbuffer(GLuint n) { glDeleteRenderbuffers(1, &n); }

Buffer makeBuffer() {
  GLuint n = 0;
  glGenBuffers(1, &n);
  return Buffer(n);
}
Texture makeTexture() {
  GLuint n = 0;
  glGenTextures(1, &n);
  return Texture(n);
}
VertexArray makeVertexArray() {
  GLuint n = 0;
  glGenVertexArrays(1, &n);
  return VertexArray(n);
}
Framebuffer makeFramebuffer() {
  GLuint n = 0;
  glGenFramebuffers(1, &n);
  return Framebuffer(n);
}
TransformFeedback makeTransformFeedback() {
  GLuint n = 0;
  glGenTransformFeedbacks(1, &n);
  return TransformFeedback(n);
}
Renderbuffer makeRenderbuffer() {
  GLuint n = 0;
  glGenRenderbuffers(1, &n);
  return Renderbuffer(n);
}

namespace {
Result<GLuint> compile(const std::string& name, GLenum type, const std::string& src) {
  const GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<std::size_t>(len > 0 ? len : 1), '\0');
    glGetShaderInfoLog(s, len, nullptr, log.data());
    glDeleteShader(s);
    return makeError("shader '" + name + "' (" + (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                     "): compile failed: " + log.data());
  }
  return s;
}
}  // namespace

Result<Program> buildProgram(const std::string& name, const std::string& vertex, const std::string& fragment,
                             const char* const* feedbackVaryings, int feedbackCount) {
  auto vs = compile(name, GL_VERTEX_SHADER, vertex);
  if (!vs) return vs.error();
  auto fs = compile(name, GL_FRAGMENT_SHADER, fragment);
  if (!fs) {
    glDeleteShader(*vs);
    return fs.error();
  }
  Program p(glCreateProgram());
  glAttachShader(p.get(), *vs);
  glAttachShader(p.get(), *fs);
  if (feedbackVaryings != nullptr)
    glTransformFeedbackVaryings(p.get(), feedbackCount, feedbackVaryings, GL_INTERLEAVED_ATTRIBS);
  glLinkProgram(p.get());
  glDeleteShader(*vs);
  glDeleteShader(*fs);
  GLint ok = 0;
  glGetProgramiv(p.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint len = 0;
    glGetProgramiv(p.get(), GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<std::size_t>(len > 0 ? len : 1), '\0');
    glGetProgramInfoLog(p.get(), len, nullptr, log.data());
    return makeError("program '" + name + "': link failed: " + log.data());
  }
  return p;
}

Status checkGl(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return {};
  char buf[128];
  std::snprintf(buf, sizeof buf, "GL error 0x%04x after %s", e, what);
  return makeError(buf);
}

}  // namespace facelight::gl::detail
