// libcamera itself behind CameraBackend / CameraHandle (camera_backend.hpp).
#include <algorithm>
#include <cctype>
#include <cstring>

#include "facelight/core/sync.hpp"
#include "facelight/drivers/libcamera/camera_backend.hpp"

namespace facelight::drivers::libcam {

namespace lc = libcamera;

namespace {

/// libcamera allows one CameraManager per process: every handle shares it while any is alive.
std::shared_ptr<lc::CameraManager> sharedManager(std::string* error) {
  static struct {
    Mutex mutex;
    std::weak_ptr<lc::CameraManager> manager FL_GUARDED_BY(mutex);
  } shared;
  Lock lock(shared.mutex);
  if (auto cm = shared.manager.lock()) return cm;
  auto cm = std::shared_ptr<lc::CameraManager>(new lc::CameraManager(), [](lc::CameraManager* p) {
    p->stop();
    delete p;
  });
  if (int r = cm->start(); r < 0) {
    *error = std::string("libcamera: CameraManager::start: ") + std::strerror(-r);
    return nullptr;
  }
  shared.manager = cm;
  return cm;
}

class RealHandle final : public CameraHandle {
 public:
  RealHandle(std::shared_ptr<lc::CameraManager> cm, std::shared_ptr<lc::Camera> camera)
      : cm_(std::move(cm)), camera_(std::move(camera)) {
    camera_->requestCompleted.connect(this, &RealHandle::onCompleted);
    camera_->disconnected.connect(this, &RealHandle::onDisconnected);
  }
  ~RealHandle() override {
    stop();
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
    requests_.clear();
    if (allocator_ && stream_) allocator_->free(stream_);
    allocator_.reset();
    camera_->release();  // also after a disconnect: the Camera object lives on, released and inert
    camera_.reset();
    cm_.reset();
  }
  RealHandle(const RealHandle&) = delete;
  RealHandle& operator=(const RealHandle&) = delete;

  StreamOutcome validate(const StreamWish& wish) override {
    StreamOutcome out;
    config_ = camera_->generateConfiguration({lc::StreamRole::VideoRecording});
    if (!config_ || config_->empty()) return out;
    lc::StreamConfiguration& sc = config_->at(0);
    out.offered = sc.formats();
    sc.pixelFormat = wish.pixelFormat;
    sc.size = wish.size;
    sc.bufferCount = wish.bufferCount;
    out.status = config_->validate();
    out.pixelFormat = sc.pixelFormat;
    out.size = sc.size;
    out.stride = sc.stride;
    out.frameSize = sc.frameSize;
    out.bufferCount = sc.bufferCount;
    return out;
  }
  int configure() override {
    if (!config_) return -EINVAL;
    const int r = camera_->configure(config_.get());
    if (r == 0) stream_ = config_->at(0).stream();
    return r;
  }
  Result<std::vector<std::vector<BufferPlane>>> allocate() override {
    if (!stream_) return makeError("allocate before configure");
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (int r = allocator_->allocate(stream_); r < 0)
      return makeError(std::string("FrameBufferAllocator::allocate: ") + std::strerror(-r));
    std::vector<std::vector<BufferPlane>> out;
    for (const auto& buf : allocator_->buffers(stream_)) {
      std::unique_ptr<lc::Request> req = camera_->createRequest(requests_.size());
      if (!req || req->addBuffer(stream_, buf.get()) < 0) return makeError("cannot build a request");
      requests_.push_back(std::move(req));
      auto& planes = out.emplace_back();
      for (const auto& p : buf->planes()) planes.push_back({p.fd.get(), p.offset, p.length});
    }
    return out;
  }
  void setHandlers(std::function<void(Completion)> onComplete, std::function<void()> onDisconnect) override {
    Lock lock(mutex_);
    onComplete_ = std::move(onComplete);
    onDisconnect_ = std::move(onDisconnect);
  }
  int start(const lc::ControlList* controls) override {
    const int r = camera_->start(controls);
    if (r == 0) {
      Lock lock(mutex_);
      running_ = true;
    }
    return r;
  }
  int queue(std::uint64_t cookie, const lc::ControlList& controls) override {
    Lock lock(mutex_);
    if (!running_ || cookie >= requests_.size()) return -EINVAL;
    lc::Request* r = requests_[cookie].get();
    r->reuse(lc::Request::ReuseBuffers);
    for (const auto& [id, v] : controls) r->controls().set(id, v);  // unsupported ids: refused by its validator
    return camera_->queueRequest(r);
  }
  void stop() override {
    {
      Lock lock(mutex_);
      if (!running_) return;
      running_ = false;
    }
    (void)camera_->stop();  // -ENODEV after a disconnect: the requests are cancelled all the same
  }

 private:
  void onCompleted(lc::Request* r) {
    Completion c;
    c.cookie = r->cookie();
    c.status = r->status();
    if (!r->buffers().empty()) {
      const lc::FrameMetadata& md = r->buffers().begin()->second->metadata();
      c.frameStatus = md.status;
      c.sequence = md.sequence;
      c.timestamp_ns = md.timestamp;
      for (const auto& p : md.planes()) c.bytesUsed.push_back(p.bytesused);
    }
    c.metadata = r->metadata();
    std::function<void(Completion)> h;
    {
      Lock lock(mutex_);
      h = onComplete_;
    }
    if (h) h(std::move(c));
  }
  void onDisconnected() {
    std::function<void()> h;
    {
      Lock lock(mutex_);
      h = onDisconnect_;
    }
    if (h) h();
  }

  std::shared_ptr<lc::CameraManager> cm_;
  std::shared_ptr<lc::Camera> camera_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  Mutex mutex_;
  bool running_ FL_GUARDED_BY(mutex_) = false;
  std::function<void(Completion)> onComplete_ FL_GUARDED_BY(mutex_);
  std::function<void()> onDisconnect_ FL_GUARDED_BY(mutex_);
};

class RealBackend final : public CameraBackend {
 public:
  Result<std::vector<CameraEntry>> cameras() override {
    std::string err;
    auto cm = sharedManager(&err);
    if (!cm) return makeError(err);
    std::vector<CameraEntry> out;
    for (const auto& c : cm->cameras()) {
      CameraEntry e{c->id(), {}};
      if (auto m = c->properties().get(lc::properties::Model)) e.model = *m;
      out.push_back(std::move(e));
    }
    return out;
  }
  Result<std::unique_ptr<CameraHandle>> acquire(const std::string& id) override {
    std::string err;
    auto cm = sharedManager(&err);
    if (!cm) return makeError(err);
    std::shared_ptr<lc::Camera> cam = cm->get(id);
    if (!cam) return makeError("libcamera: no camera " + id + " (gone?)");
    if (int r = cam->acquire(); r < 0)
      return makeError("libcamera: acquire " + id + ": " + std::strerror(-r) + " (in use by another process?)");
    return std::unique_ptr<CameraHandle>(std::make_unique<RealHandle>(std::move(cm), std::move(cam)));
  }
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::shared_ptr<CameraBackend> libcameraBackend() { return std::make_shared<RealBackend>(); }

Result<CameraEntry> selectCamera(const std::vector<CameraEntry>& cameras, const std::string& selector) {
  std::string seen;
  for (const auto& c : cameras)
    seen += (seen.empty() ? "" : ", ") + c.id + (c.model.empty() ? "" : " (" + c.model + ")");
  if (cameras.empty()) return makeError("libcamera sees no camera");
  if (selector.empty()) {
    if (cameras.size() == 1) return cameras.front();
    return makeError("several cameras and none named (give the id, the sensor model or a part of the id): " + seen);
  }
  for (const auto& c : cameras)
    if (c.id == selector) return c;
  for (const bool byModel : {true, false}) {
    std::vector<const CameraEntry*> hits;
    for (const auto& c : cameras)
      if (byModel ? lower(c.model) == lower(selector) : c.id.find(selector) != std::string::npos) hits.push_back(&c);
    if (hits.size() == 1) return *hits.front();
    if (hits.size() > 1)
      return makeError("'" + selector + "' matches " + std::to_string(hits.size()) + " cameras (" +
                       (byModel ? "by model" : "by id") + "): name one by a part of its id; libcamera sees: " + seen);
  }
  return makeError("no camera '" + selector + "'; libcamera sees: " + seen);
}

std::string describeOffer(const lc::StreamFormats& formats) {
  std::string out;
  for (const lc::PixelFormat& pf : formats.pixelformats()) {
    std::string sizes;
    const std::vector<lc::Size> list = formats.sizes(pf);
    if (!list.empty() && list.size() <= 6) {
      for (const auto& s : list) sizes += (sizes.empty() ? "" : ", ") + s.toString();
    } else {
      const lc::SizeRange r = formats.range(pf);
      sizes = r.min.toString() + "-" + r.max.toString();
    }
    out += (out.empty() ? "" : ", ") + pf.toString() + " (" + sizes + ")";
  }
  return out.empty() ? "nothing" : out;
}

}  // namespace facelight::drivers::libcam
