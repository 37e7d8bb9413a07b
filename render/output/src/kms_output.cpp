// GBM + EGL + atomic KMS with page flip, after kmscube (drm-atomic.c, drm-common.c, common.c): the smallest correct
// loop. Every DRM/GBM/EGL handle is owned by a RAII member; members are declared in creation order, so they are
// destroyed EGL first, then the GBM surface and device, then the DRM fd.
#include <GLES3/gl3.h>
#include <fcntl.h>
#include <gbm.h>
#include <poll.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <vector>

#include "egl.hpp"
#include "facelight/render/output.hpp"

namespace facelight::output {
namespace {

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
      if (fd_ >= 0) ::close(fd_);
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_ = -1;
};

template <class T, void (*Free)(T*)>
struct DrmDeleter {
  void operator()(T* p) const {
    if (p != nullptr) Free(p);
  }
};
using ResPtr = std::unique_ptr<drmModeRes, DrmDeleter<drmModeRes, drmModeFreeResources>>;
using ConnectorPtr = std::unique_ptr<drmModeConnector, DrmDeleter<drmModeConnector, drmModeFreeConnector>>;
using EncoderPtr = std::unique_ptr<drmModeEncoder, DrmDeleter<drmModeEncoder, drmModeFreeEncoder>>;
using PlaneResPtr = std::unique_ptr<drmModePlaneRes, DrmDeleter<drmModePlaneRes, drmModeFreePlaneResources>>;
using PlanePtr = std::unique_ptr<drmModePlane, DrmDeleter<drmModePlane, drmModeFreePlane>>;
using PropsPtr =
    std::unique_ptr<drmModeObjectProperties, DrmDeleter<drmModeObjectProperties, drmModeFreeObjectProperties>>;
using PropPtr = std::unique_ptr<drmModePropertyRes, DrmDeleter<drmModePropertyRes, drmModeFreeProperty>>;
using AtomicPtr = std::unique_ptr<drmModeAtomicReq, DrmDeleter<drmModeAtomicReq, drmModeAtomicFree>>;
struct GbmDeviceDeleter {
  void operator()(gbm_device* d) const { gbm_device_destroy(d); }
};
struct GbmSurfaceDeleter {
  void operator()(gbm_surface* s) const { gbm_surface_destroy(s); }
};

std::string errnoText() { return std::strerror(errno); }

/// name → property id of one KMS object.
Result<std::map<std::string, std::uint32_t>> objectProperties(int fd, std::uint32_t id, std::uint32_t type,
                                                              const char* what) {
  PropsPtr props(drmModeObjectGetProperties(fd, id, type));
  if (!props) return makeError(std::string("KMS output: cannot read the properties of the ") + what);
  std::map<std::string, std::uint32_t> out;
  for (std::uint32_t i = 0; i < props->count_props; ++i) {
    PropPtr p(drmModeGetProperty(fd, props->props[i]));
    if (p) out[p->name] = p->prop_id;
  }
  return out;
}

/// The buffer's framebuffer id, created on first use and removed with the buffer (gbm user data).
struct FbHolder {
  int fd;
  std::uint32_t fb;
};
void destroyFb(gbm_bo* /*bo*/, void* data) {
  auto* h = static_cast<FbHolder*>(data);
  if (h->fb != 0) drmModeRmFB(h->fd, h->fb);
  delete h;
}
Result<std::uint32_t> framebufferFor(int fd, gbm_bo* bo) {
  if (auto* h = static_cast<FbHolder*>(gbm_bo_get_user_data(bo))) return h->fb;
  const std::uint32_t w = gbm_bo_get_width(bo), hgt = gbm_bo_get_height(bo);
  std::uint32_t handles[4] = {gbm_bo_get_handle(bo).u32, 0, 0, 0};
  std::uint32_t strides[4] = {gbm_bo_get_stride(bo), 0, 0, 0};
  std::uint32_t offsets[4] = {0, 0, 0, 0};
  std::uint32_t fb = 0;
  if (drmModeAddFB2(fd, w, hgt, gbm_bo_get_format(bo), handles, strides, offsets, &fb, 0) != 0)
    return makeError("KMS output: drmModeAddFB2 failed: " + errnoText());
  gbm_bo_set_user_data(bo, new FbHolder{fd, fb}, destroyFb);
  return fb;
}

class KmsOutputImpl final : public KmsOutput {
 public:
  ~KmsOutputImpl() override {
    if (previous_ != nullptr) gbm_surface_release_buffer(surface_.get(), previous_);
    if (modeBlob_ != 0) drmModeDestroyPropertyBlob(fd_.get(), modeBlob_);
  }
  int width() const override { return static_cast<int>(mode_.hdisplay); }
  int height() const override { return static_cast<int>(mode_.vdisplay); }
  std::string_view name() const override { return "kms"; }
  unsigned drawFramebuffer() const override { return 0; }
  std::uint64_t framesPresented() const override { return frames_; }

  Status beginFrame() override {
    if (Status s = context_.makeCurrent(); !s) return makeError("KMS output: " + s.error().message);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, width(), height());
    return {};
  }

  Status present() override {
    if (eglSwapBuffers(display_.get(), context_.surface()) != EGL_TRUE)
      return makeError("KMS output: eglSwapBuffers failed: " + egl::lastError());
    gbm_bo* bo = gbm_surface_lock_front_buffer(surface_.get());
    if (bo == nullptr) return makeError("KMS output: gbm_surface_lock_front_buffer failed");
    auto fb = framebufferFor(fd_.get(), bo);
    if (!fb) {
      gbm_surface_release_buffer(surface_.get(), bo);
      return fb.error();
    }
    AtomicPtr req(drmModeAtomicAlloc());
    const bool first = frames_ == 0;
    if (first) {
      drmModeAtomicAddProperty(req.get(), connectorId_, connProps_["CRTC_ID"], crtcId_);
      drmModeAtomicAddProperty(req.get(), crtcId_, crtcProps_["MODE_ID"], modeBlob_);
      drmModeAtomicAddProperty(req.get(), crtcId_, crtcProps_["ACTIVE"], 1);
    }
    auto plane = [&](const char* prop, std::uint64_t v) {
      drmModeAtomicAddProperty(req.get(), planeId_, planeProps_[prop], v);
    };
    plane("FB_ID", fb.value());
    plane("CRTC_ID", crtcId_);
    plane("SRC_X", 0);
    plane("SRC_Y", 0);
    plane("SRC_W", static_cast<std::uint64_t>(mode_.hdisplay) << 16);  // 16.16 fixed point
    plane("SRC_H", static_cast<std::uint64_t>(mode_.vdisplay) << 16);
    plane("CRTC_X", 0);
    plane("CRTC_Y", 0);
    plane("CRTC_W", mode_.hdisplay);
    plane("CRTC_H", mode_.vdisplay);
    const std::uint32_t flags =
        first ? DRM_MODE_ATOMIC_ALLOW_MODESET : (DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT);
    if (drmModeAtomicCommit(fd_.get(), req.get(), flags, this) != 0) {
      gbm_surface_release_buffer(surface_.get(), bo);
      return makeError(std::string("KMS output: atomic ") + (first ? "modeset" : "page flip") +
                       " failed: " + errnoText());
    }
    if (!first) {
      if (Status s = waitForFlip(); !s) {
        gbm_surface_release_buffer(surface_.get(), bo);
        return s;
      }
    }
    // The flip is done: the buffer scanned out before is free for rendering again.
    if (previous_ != nullptr) gbm_surface_release_buffer(surface_.get(), previous_);
    previous_ = bo;
    ++frames_;
    return {};
  }

  static Result<std::unique_ptr<Output>> open(const KmsOptions& o);

 private:
  KmsOutputImpl() = default;

  Status waitForFlip() {
    flipDone_ = false;
    drmEventContext ev{};
    ev.version = 2;
    ev.page_flip_handler = [](int, unsigned, unsigned, unsigned, void* user) {
      static_cast<KmsOutputImpl*>(user)->flipDone_ = true;
    };
    while (!flipDone_) {
      pollfd p{fd_.get(), POLLIN, 0};
      const int r = ::poll(&p, 1, 1000);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return makeError("KMS output: poll on the DRM fd failed: " + errnoText());
      if (r == 0) return makeError("KMS output: page flip did not complete within 1 s");
      if (drmHandleEvent(fd_.get(), &ev) != 0) return makeError("KMS output: drmHandleEvent failed: " + errnoText());
    }
    return {};
  }

  UniqueFd fd_;
  std::unique_ptr<gbm_device, GbmDeviceDeleter> gbm_;
  std::unique_ptr<gbm_surface, GbmSurfaceDeleter> surface_;
  egl::Display display_;
  egl::Context context_;
  drmModeModeInfo mode_{};
  std::uint32_t connectorId_ = 0, crtcId_ = 0, planeId_ = 0, modeBlob_ = 0;
  std::map<std::string, std::uint32_t> connProps_, crtcProps_, planeProps_;
  gbm_bo* previous_ = nullptr;
  std::uint64_t frames_ = 0;
  bool flipDone_ = false;
};

std::string connectorName(const drmModeConnector& c) {
  const char* t = drmModeGetConnectorTypeName(c.connector_type);
  return std::string(t != nullptr ? t : "Unknown") + "-" + std::to_string(c.connector_type_id);
}

Result<std::unique_ptr<Output>> KmsOutputImpl::open(const KmsOptions& o) {
  std::vector<std::filesystem::path> candidates;
  if (!o.device.empty()) {
    candidates.push_back(o.device);
  } else {
    std::error_code ec;
    if (!std::filesystem::is_directory("/dev/dri", ec))
      return makeError(
          "KMS output: no DRM device: /dev/dri does not exist (no display hardware or driver on this machine); "
          "use the surfaceless output for headless rendering");
    for (int i = 0; i < 16; ++i) {
      const std::filesystem::path p = "/dev/dri/card" + std::to_string(i);
      if (std::filesystem::exists(p, ec)) candidates.push_back(p);
    }
    if (candidates.empty()) return makeError("KMS output: no /dev/dri/card* device node");
  }
  std::string why;
  for (const auto& path : candidates) {
    std::unique_ptr<KmsOutputImpl> k(new KmsOutputImpl());
    k->fd_ = UniqueFd(::open(path.c_str(), O_RDWR | O_CLOEXEC));
    const int fd = k->fd_.get();
    if (fd < 0) {
      why += "'" + path.string() + "': cannot open: " + errnoText() + "; ";
      continue;
    }
    if (drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1) != 0 ||
        drmSetClientCap(fd, DRM_CLIENT_CAP_ATOMIC, 1) != 0) {
      why += "'" + path.string() + "': no atomic modesetting; ";
      continue;
    }
    ResPtr res(drmModeGetResources(fd));
    if (!res) {
      why += "'" + path.string() + "': not a KMS device; ";
      continue;
    }
    ConnectorPtr conn;
    for (int i = 0; i < res->count_connectors && !conn; ++i) {
      ConnectorPtr c(drmModeGetConnector(fd, res->connectors[i]));
      if (!c || c->connection != DRM_MODE_CONNECTED || c->count_modes == 0) continue;
      if (!o.connector.empty() && connectorName(*c) != o.connector) continue;
      conn = std::move(c);
    }
    if (!conn) {
      why += "'" + path.string() + "': no connected display" +
             (o.connector.empty() ? std::string() : " named " + o.connector) + "; ";
      continue;
    }
    k->connectorId_ = conn->connector_id;
    k->mode_ = conn->modes[0];
    for (int i = 0; i < conn->count_modes; ++i) {
      if ((conn->modes[i].type & DRM_MODE_TYPE_PREFERRED) != 0) {
        k->mode_ = conn->modes[i];
        break;
      }
    }
    int crtcIndex = -1;
    if (EncoderPtr enc(drmModeGetEncoder(fd, conn->encoder_id)); enc && enc->crtc_id != 0) {
      for (int i = 0; i < res->count_crtcs; ++i)
        if (res->crtcs[i] == enc->crtc_id) crtcIndex = i;
    }
    for (int e = 0; e < conn->count_encoders && crtcIndex < 0; ++e) {
      EncoderPtr enc(drmModeGetEncoder(fd, conn->encoders[e]));
      for (int i = 0; enc && i < res->count_crtcs && crtcIndex < 0; ++i)
        if ((enc->possible_crtcs & (1u << i)) != 0) crtcIndex = i;
    }
    if (crtcIndex < 0) {
      why += "'" + path.string() + "': no CRTC for connector " + connectorName(*conn) + "; ";
      continue;
    }
    k->crtcId_ = res->crtcs[crtcIndex];
    PlaneResPtr planes(drmModeGetPlaneResources(fd));
    for (std::uint32_t i = 0; planes && i < planes->count_planes && k->planeId_ == 0; ++i) {
      PlanePtr pl(drmModeGetPlane(fd, planes->planes[i]));
      if (!pl || (pl->possible_crtcs & (1u << crtcIndex)) == 0) continue;
      PropsPtr props(drmModeObjectGetProperties(fd, pl->plane_id, DRM_MODE_OBJECT_PLANE));
      for (std::uint32_t p = 0; props && p < props->count_props; ++p) {
        PropPtr prop(drmModeGetProperty(fd, props->props[p]));
        if (prop && std::strcmp(prop->name, "type") == 0 && props->prop_values[p] == DRM_PLANE_TYPE_PRIMARY)
          k->planeId_ = pl->plane_id;
      }
    }
    if (k->planeId_ == 0) {
      why += "'" + path.string() + "': no primary plane for the CRTC; ";
      continue;
    }
    auto cp = objectProperties(fd, k->connectorId_, DRM_MODE_OBJECT_CONNECTOR, "connector");
    auto rp = objectProperties(fd, k->crtcId_, DRM_MODE_OBJECT_CRTC, "CRTC");
    auto pp = objectProperties(fd, k->planeId_, DRM_MODE_OBJECT_PLANE, "plane");
    if (!cp || !rp || !pp) return makeError("KMS output: '" + path.string() + "': cannot read KMS properties");
    k->connProps_ = *cp;
    k->crtcProps_ = *rp;
    k->planeProps_ = *pp;
    if (drmModeCreatePropertyBlob(fd, &k->mode_, sizeof k->mode_, &k->modeBlob_) != 0)
      return makeError("KMS output: '" + path.string() + "': cannot create the mode blob: " + errnoText());

    k->gbm_.reset(gbm_create_device(fd));
    if (!k->gbm_) return makeError("KMS output: '" + path.string() + "': gbm_create_device failed");
    k->surface_.reset(gbm_surface_create(k->gbm_.get(), k->mode_.hdisplay, k->mode_.vdisplay, GBM_FORMAT_XRGB8888,
                                         GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING));
    if (!k->surface_) return makeError("KMS output: '" + path.string() + "': gbm_surface_create failed");
    auto d = egl::openPlatformDisplay(EGL_PLATFORM_GBM_KHR, k->gbm_.get(), "gbm");
    if (!d) return d.error();
    k->display_ = std::move(d.value());
    const EGLint want[] = {EGL_SURFACE_TYPE,
                           EGL_WINDOW_BIT,
                           EGL_RED_SIZE,
                           8,
                           EGL_GREEN_SIZE,
                           8,
                           EGL_BLUE_SIZE,
                           8,
                           EGL_ALPHA_SIZE,
                           0,
                           EGL_DEPTH_SIZE,
                           24,
                           EGL_RENDERABLE_TYPE,
                           EGL_OPENGL_ES3_BIT,
                           EGL_NONE};
    EGLint n = 0;
    eglChooseConfig(k->display_.get(), want, nullptr, 0, &n);
    std::vector<EGLConfig> configs(static_cast<std::size_t>(std::max(n, 0)));
    eglChooseConfig(k->display_.get(), want, configs.data(), n, &n);
    EGLConfig config = nullptr;
    for (EGLConfig c : configs) {
      EGLint id = 0;
      if (eglGetConfigAttrib(k->display_.get(), c, EGL_NATIVE_VISUAL_ID, &id) && id == GBM_FORMAT_XRGB8888) {
        config = c;
        break;
      }
    }
    if (config == nullptr) return makeError("KMS output: no EGL config matching GBM_FORMAT_XRGB8888");
    auto ctx = egl::createGles3Context(k->display_.get(), config);
    if (!ctx) return ctx.error();
    EGLSurface s = eglCreateWindowSurface(k->display_.get(), config,
                                          reinterpret_cast<EGLNativeWindowType>(k->surface_.get()), nullptr);
    k->context_ = egl::Context(k->display_.get(), ctx.value(), s);
    if (s == EGL_NO_SURFACE) return makeError("KMS output: eglCreateWindowSurface failed: " + egl::lastError());
    if (Status st = k->context_.makeCurrent(); !st) return makeError("KMS output: " + st.error().message);
    return std::unique_ptr<Output>(std::move(k));
  }
  return makeError("KMS output: no usable display: " + why);
}

}  // namespace

Result<std::unique_ptr<Output>> KmsOutput::create(const KmsOptions& options) { return KmsOutputImpl::open(options); }

}  // namespace facelight::output
