#pragma once
// RAII for GL objects (private to render/gl). Every name is deleted by its owner; all calls on the render thread
// with the output's context current.
#include <GLES3/gl3.h>

#include <string>
#include <utility>

#include "facelight/core/result.hpp"

namespace facelight::gl::detail {

template <void (*Delete)(GLuint)>
class Name {
 public:
  Name() = default;
  explicit Name(GLuint n) : n_(n) {}
  ~Name() {
    if (n_ != 0) Delete(n_);
  }
  Name(Name&& o) noexcept : n_(std::exchange(o.n_, 0)) {}
  Name& operator=(Name&& o) noexcept {
    if (this != &o) {
      if (n_ != 0) Delete(n_);
      n_ = std::exchange(o.n_, 0);
    }
    return *this;
  }
  Name(const Name&) = delete;
  Name& operator=(const Name&) = delete;
  [[nodiscard]] GLuint get() const { return n_; }

 private:
  GLuint n_ = 0;
};

void deleteBuffer(GLuint n);
void deleteTexture(GLuint n);
void deleteVertexArray(GLuint n);
void deleteFramebuffer(GLuint n);
void deleteProgram(GLuint n);
void deleteTransformFeedback(GLuint n);
void deleteRenderbuffer(GLuint n);

using Buffer = Name<deleteBuffer>;
using Texture = Name<deleteTexture>;
using VertexArray = Name<deleteVertexArray>;
using Framebuffer = Name<deleteFramebuffer>;
using Program = Name<deleteProgram>;
using TransformFeedback = Name<deleteTransformFeedback>;
using Renderbuffer = Name<deleteRenderbuffer>;

[[nodiscard]] Buffer makeBuffer();
[[nodiscard]] Texture makeTexture();
[[nodiscard]] VertexArray makeVertexArray();
[[nodiscard]] Framebuffer makeFramebuffer();
[[nodiscard]] TransformFeedback makeTransformFeedback();
[[nodiscard]] Renderbuffer makeRenderbuffer();

/// Compiles and links; `name` labels errors (with the info log). `feedbackVaryings` (may be null) are captured
/// interleaved by transform feedback.
[[nodiscard]] Result<Program> buildProgram(const std::string& name, const std::string& vertex,
                                           const std::string& fragment, const char* const* feedbackVaryings = nullptr,
                                           int feedbackCount = 0);

/// "GL error 0x0502 after <what>" or ok.
[[nodiscard]] Status checkGl(const char* what);

}  // namespace facelight::gl::detail
