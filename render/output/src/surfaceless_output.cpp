#include <GLES3/gl3.h>
#include <dlfcn.h>

#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egl.hpp"
#include "facelight/render/output.hpp"

namespace facelight::output {

namespace {
/// Mesa unloads its DRI driver when the last display is terminated; the driver's allocations then look leaked to
/// LeakSanitizer (their only references lived in the unloaded library) and reloading it costs ~100 ms per output.
/// Pin whichever Mesa drivers are loaded (RTLD_NOLOAD: nothing new is loaded) for the life of the process.
void keepDriversResident() {
  for (const char* lib :
       {"libEGL_mesa.so.0", "libgallium_dri.so", "swrast_dri.so", "kms_swrast_dri.so",
        "/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so", "/usr/lib/x86_64-linux-gnu/dri/kms_swrast_dri.so",
        "/usr/lib/aarch64-linux-gnu/dri/v3d_dri.so", "/usr/lib/aarch64-linux-gnu/dri/vc4_dri.so"}) {
    if (void* h = dlopen(lib, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) dlclose(h);
  }
}
}  // namespace

struct SurfacelessOutput::Egl {
  egl::Display display;
  egl::Context context;
};

SurfacelessOutput::SurfacelessOutput(SurfacelessOptions options, std::unique_ptr<Egl> e)
    : options_(std::move(options)), egl_(std::move(e)) {}

SurfacelessOutput::~SurfacelessOutput() {
  if (egl_ && egl_->context.makeCurrent().ok()) {
    if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
    if (colour_ != 0) glDeleteRenderbuffers(1, &colour_);
    if (depth_ != 0) glDeleteRenderbuffers(1, &depth_);
  }
}

Result<std::unique_ptr<SurfacelessOutput>> SurfacelessOutput::create(const SurfacelessOptions& options) {
  if (options.width <= 0 || options.height <= 0 || options.width > 16384 || options.height > 16384)
    return makeError("surfaceless output: size " + std::to_string(options.width) + "x" +
                     std::to_string(options.height) + " outside 1..16384");
  auto e = std::make_unique<Egl>();
  auto d = egl::openPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "surfaceless");
  if (!d) return d.error();
  e->display = std::move(d.value());
  const char* ext = eglQueryString(e->display.get(), EGL_EXTENSIONS);
  if (ext == nullptr || std::strstr(ext, "EGL_KHR_surfaceless_context") == nullptr)
    return makeError("surfaceless output: the EGL display has no EGL_KHR_surfaceless_context");
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (std::strstr(ext, "EGL_KHR_no_config_context") == nullptr) {
    const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
    EGLint n = 0;
    if (eglChooseConfig(e->display.get(), want, &config, 1, &n) != EGL_TRUE || n < 1)
      return makeError("surfaceless output: no GLES 3 EGL config: " + egl::lastError());
  }
  auto c = egl::createGles3Context(e->display.get(), config);
  if (!c) return c.error();
  e->context = egl::Context(e->display.get(), c.value(), EGL_NO_SURFACE);
  if (Status s = e->context.makeCurrent(); !s) return makeError("surfaceless output: " + s.error().message);

  keepDriversResident();
  std::unique_ptr<SurfacelessOutput> out(new SurfacelessOutput(options, std::move(e)));
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  out->renderer_ = r != nullptr ? r : "?";
  glGenFramebuffers(1, &out->fbo_);
  glGenRenderbuffers(1, &out->colour_);
  glGenRenderbuffers(1, &out->depth_);
  glBindRenderbuffer(GL_RENDERBUFFER, out->colour_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, options.width, options.height);
  glBindRenderbuffer(GL_RENDERBUFFER, out->depth_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, options.width, options.height);
  glBindFramebuffer(GL_FRAMEBUFFER, out->fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, out->colour_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, out->depth_);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "surfaceless output: framebuffer incomplete (0x%04x)", status);
    return makeError(buf);
  }
  return out;
}

Status SurfacelessOutput::beginFrame() {
  if (Status s = egl_->context.makeCurrent(); !s) return makeError("surfaceless output: " + s.error().message);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, options_.width, options_.height);
  return {};
}

Result<RgbaFrame> Output::readDrawn() const {
  const int w = width(), h = height();
  if (w <= 0 || h <= 0) return makeError(std::string(name()) + ": no frame size");
  glBindFramebuffer(GL_READ_FRAMEBUFFER, drawFramebuffer());
  std::vector<std::uint8_t> raw(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, raw.data());
  if (const GLenum err = glGetError(); err != GL_NO_ERROR)
    return makeError(std::string(name()) + ": glReadPixels failed (GL error " + std::to_string(err) + ")");
  RgbaFrame f;
  f.width = w;
  f.height = h;
  f.pixels.resize(raw.size());
  const std::size_t row = static_cast<std::size_t>(w) * 4;
  for (int y = 0; y < h; ++y)  // GL's origin is the bottom row
    std::memcpy(f.pixels.data() + static_cast<std::size_t>(y) * row,
                raw.data() + static_cast<std::size_t>(h - 1 - y) * row, row);
  return f;
}

Status SurfacelessOutput::present() {
  if (Status s = egl_->context.makeCurrent(); !s) return makeError("surfaceless output: " + s.error().message);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  if (options_.readBack || options_.recordDirectory) {
    auto f = readDrawn();
    if (!f) return f.error();
    last_ = std::move(*f);
  } else {
    glFinish();
  }
  if (options_.recordDirectory) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06llu.png", static_cast<unsigned long long>(frames_));
    if (Status s = writePng(last_, *options_.recordDirectory / name); !s) return s;
  }
  ++frames_;
  return {};
}

Status writePng(const RgbaFrame& f, const std::filesystem::path& path) {
  if (f.width <= 0 || f.height <= 0 ||
      f.pixels.size() != static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height) * 4)
    return makeError("'" + path.string() + "': no frame to write");
  const cv::Mat rgba(f.height, f.width, CV_8UC4, const_cast<std::uint8_t*>(f.pixels.data()));
  cv::Mat bgra;
  cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
  try {
    if (!cv::imwrite(path.string(), bgra)) return makeError("'" + path.string() + "': PNG write failed");
  } catch (const cv::Exception& e) {
    return makeError("'" + path.string() + "': PNG write failed: " + e.what());
  }
  return {};
}

Result<RgbaFrame> readPng(const std::filesystem::path& path) {
  const cv::Mat bgra = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (bgra.empty()) return makeError("'" + path.string() + "': cannot read PNG");
  cv::Mat rgba;
  if (bgra.channels() == 4) {
    cv::cvtColor(bgra, rgba, cv::COLOR_BGRA2RGBA);
  } else if (bgra.channels() == 3) {
    cv::cvtColor(bgra, rgba, cv::COLOR_BGR2RGBA);
  } else {
    cv::cvtColor(bgra, rgba, cv::COLOR_GRAY2RGBA);
  }
  RgbaFrame f;
  f.width = rgba.cols;
  f.height = rgba.rows;
  f.pixels.assign(rgba.data, rgba.data + rgba.total() * 4);
  return f;
}

}  // namespace facelight::output
