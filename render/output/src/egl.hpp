#pragma once
// RAII for EGL handles and the shared context set-up of both outputs (private to render/output).
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <string>

#include "facelight/core/result.hpp"

namespace facelight::output::egl {

/// "EGL_BAD_ALLOC (0x3003)" for the current eglGetError().
[[nodiscard]] std::string lastError();

/// An initialised EGLDisplay; eglTerminate when the last Display of that handle goes (see egl.cpp).
class Display {
 public:
  Display() = default;
  explicit Display(EGLDisplay d);
  ~Display();
  Display(Display&& o) noexcept : d_(o.d_) { o.d_ = EGL_NO_DISPLAY; }
  Display& operator=(Display&& o) noexcept;
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;
  [[nodiscard]] EGLDisplay get() const { return d_; }

 private:
  EGLDisplay d_ = EGL_NO_DISPLAY;
};

/// A GLES 3 context (and optional window surface) on a display; released (and un-made current) on destruction.
class Context {
 public:
  Context() = default;
  Context(EGLDisplay d, EGLContext c, EGLSurface s) : d_(d), c_(c), s_(s) {}
  ~Context();
  Context(Context&& o) noexcept : d_(o.d_), c_(o.c_), s_(o.s_) { o.c_ = EGL_NO_CONTEXT, o.s_ = EGL_NO_SURFACE; }
  Context& operator=(Context&& o) noexcept;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  [[nodiscard]] EGLContext get() const { return c_; }
  [[nodiscard]] EGLSurface surface() const { return s_; }
  [[nodiscard]] Status makeCurrent() const;

 private:
  void release();
  EGLDisplay d_ = EGL_NO_DISPLAY;
  EGLContext c_ = EGL_NO_CONTEXT;
  EGLSurface s_ = EGL_NO_SURFACE;
};

/// eglGetPlatformDisplay(platform, native) + eglInitialize; `what` names the platform in errors.
[[nodiscard]] Result<Display> openPlatformDisplay(EGLenum platform, void* native, const char* what);
/// A GLES 3.0 context on `config` (EGL_NO_CONFIG_KHR allowed when the display has EGL_KHR_no_config_context).
[[nodiscard]] Result<EGLContext> createGles3Context(EGLDisplay d, EGLConfig config);

}  // namespace facelight::output::egl
