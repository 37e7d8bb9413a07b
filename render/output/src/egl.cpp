#include "egl.hpp"

#include <cstdio>
#include <cstring>
#include <map>

#include "facelight/core/sync.hpp"

namespace facelight::output::egl {

std::string lastError() {
  const EGLint e = eglGetError();
  const char* name = "unknown EGL error";
  switch (e) {
    case EGL_SUCCESS: name = "EGL_SUCCESS"; break;
    case EGL_NOT_INITIALIZED: name = "EGL_NOT_INITIALIZED"; break;
    case EGL_BAD_ACCESS: name = "EGL_BAD_ACCESS"; break;
    case EGL_BAD_ALLOC: name = "EGL_BAD_ALLOC"; break;
    case EGL_BAD_ATTRIBUTE: name = "EGL_BAD_ATTRIBUTE"; break;
    case EGL_BAD_CONFIG: name = "EGL_BAD_CONFIG"; break;
    case EGL_BAD_CONTEXT: name = "EGL_BAD_CONTEXT"; break;
    case EGL_BAD_CURRENT_SURFACE: name = "EGL_BAD_CURRENT_SURFACE"; break;
    case EGL_BAD_DISPLAY: name = "EGL_BAD_DISPLAY"; break;
    case EGL_BAD_MATCH: name = "EGL_BAD_MATCH"; break;
    case EGL_BAD_NATIVE_PIXMAP: name = "EGL_BAD_NATIVE_PIXMAP"; break;
    case EGL_BAD_NATIVE_WINDOW: name = "EGL_BAD_NATIVE_WINDOW"; break;
    case EGL_BAD_PARAMETER: name = "EGL_BAD_PARAMETER"; break;
    case EGL_BAD_SURFACE: name = "EGL_BAD_SURFACE"; break;
    case EGL_CONTEXT_LOST: name = "EGL_CONTEXT_LOST"; break;
    default: break;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s (0x%04x)", name, static_cast<unsigned>(e));
  return buf;
}

namespace {
// eglGetPlatformDisplay returns the SAME EGLDisplay for the same platform and native display, and eglTerminate is
// not reference counted (EGL 1.5 §3.2): two outputs on one display must not terminate it under each other. This
// process-wide count (the only global of render/output) terminates it when the last owner goes.
struct DisplayRefs {
  Mutex mutex;
  std::map<EGLDisplay, int> owners FL_GUARDED_BY(mutex);
};
DisplayRefs& displayRefs() {
  static DisplayRefs refs;
  return refs;
}
void retain(EGLDisplay d) {
  DisplayRefs& r = displayRefs();
  Lock lock(r.mutex);
  ++r.owners[d];
}
void releaseDisplay(EGLDisplay d) {
  if (d == EGL_NO_DISPLAY) return;
  DisplayRefs& r = displayRefs();
  Lock lock(r.mutex);
  auto it = r.owners.find(d);
  if (it == r.owners.end() || --it->second > 0) return;
  r.owners.erase(it);
  eglTerminate(d);
}
}  // namespace

Display::Display(EGLDisplay d) : d_(d) { retain(d); }

Display::~Display() { releaseDisplay(d_); }

Display& Display::operator=(Display&& o) noexcept {
  if (this != &o) {
    releaseDisplay(d_);
    d_ = o.d_;
    o.d_ = EGL_NO_DISPLAY;
  }
  return *this;
}

Context::~Context() { release(); }

Context& Context::operator=(Context&& o) noexcept {
  if (this != &o) {
    release();
    d_ = o.d_;
    c_ = o.c_;
    s_ = o.s_;
    o.c_ = EGL_NO_CONTEXT;
    o.s_ = EGL_NO_SURFACE;
  }
  return *this;
}

void Context::release() {
  if (c_ == EGL_NO_CONTEXT && s_ == EGL_NO_SURFACE) return;
  if (eglGetCurrentContext() == c_) eglMakeCurrent(d_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (s_ != EGL_NO_SURFACE) eglDestroySurface(d_, s_);
  if (c_ != EGL_NO_CONTEXT) eglDestroyContext(d_, c_);
  c_ = EGL_NO_CONTEXT;
  s_ = EGL_NO_SURFACE;
}

Status Context::makeCurrent() const {
  if (eglGetCurrentContext() == c_ && eglGetCurrentSurface(EGL_DRAW) == s_) return {};
  if (eglMakeCurrent(d_, s_, s_, c_) != EGL_TRUE) return makeError("eglMakeCurrent failed: " + lastError());
  return {};
}

Result<Display> openPlatformDisplay(EGLenum platform, void* native, const char* what) {
  const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (clientExt == nullptr || std::strstr(clientExt, "EGL_EXT_platform_base") == nullptr)
    return makeError(std::string("EGL (") + what + "): the EGL client has no EGL_EXT_platform_base");
  auto getPlatformDisplay =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (getPlatformDisplay == nullptr)
    return makeError(std::string("EGL (") + what + "): eglGetPlatformDisplayEXT is not available");
  EGLDisplay d = getPlatformDisplay(platform, native, nullptr);
  if (d == EGL_NO_DISPLAY) return makeError(std::string("EGL (") + what + "): no display: " + lastError());
  EGLint major = 0, minor = 0;
  if (eglInitialize(d, &major, &minor) != EGL_TRUE)
    return makeError(std::string("EGL (") + what + "): eglInitialize failed: " + lastError());
  Display disp(d);
  if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE)
    return makeError(std::string("EGL (") + what + "): eglBindAPI(GLES) failed: " + lastError());
  return disp;
}

Result<EGLContext> createGles3Context(EGLDisplay d, EGLConfig config) {
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
  EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, attribs);
  if (c == EGL_NO_CONTEXT) return makeError("EGL: cannot create a GLES 3.0 context: " + lastError());
  return c;
}

}  // namespace facelight::output::egl
