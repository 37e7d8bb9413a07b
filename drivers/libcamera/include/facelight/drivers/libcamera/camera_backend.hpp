#pragma once
// The few libcamera calls LibcameraCapture makes, behind an interface (the same kind of seam as drivers/v4l2's
// V4l2Io), so that the capture code runs against libcamera (libcameraBackend()) and against a fake camera
// (FakeLibcameraBackend, fake_camera.hpp) that completes requests with metadata. The interface speaks libcamera's
// own types: PixelFormat, Size, StreamFormats, CameraConfiguration::Status, Request::Status, FrameMetadata::Status
// and the ControlList of controls::ExposureTime, AnalogueGain, ColourTemperature, SensorTimestamp, ...
//
// Ownership: a CameraHandle is one ACQUIRED camera. Destroying it stops the camera if it runs, drops the requests,
// frees the allocator's buffers and releases the camera, in that order — also after the camera has disappeared.
// The plane descriptors allocate() returns stay owned by the handle (the capture mmaps and unmaps them itself).
//
// Threads: one thread drives a handle; completions and the disconnect arrive on the backend's own thread through
// the handlers given to setHandlers() (they must not call back into the handle). queue() may be called from any
// thread (a frame released on a consumer thread re-queues its request).
#include <libcamera/libcamera.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::drivers::libcam {

struct CameraEntry {
  std::string id;     ///< libcamera's id, e.g. /base/axi/pcie@120000/rp1/i2c@88000/imx219@10
  std::string model;  ///< properties::Model, e.g. imx219 (empty if the camera does not say)
};

/// One plane of one allocated buffer: a dmabuf (or, in the fake, a memfd), the plane's offset and length in it.
struct BufferPlane {
  int fd = -1;
  std::size_t offset = 0;
  std::size_t length = 0;
};

/// What LibcameraCapture asks of the camera's one stream (role VideoRecording).
struct StreamWish {
  libcamera::PixelFormat pixelFormat;
  libcamera::Size size;
  unsigned bufferCount = 4;
};

/// The stream configuration after CameraConfiguration::validate(), and what the camera offers.
struct StreamOutcome {
  libcamera::CameraConfiguration::Status status = libcamera::CameraConfiguration::Invalid;
  libcamera::PixelFormat pixelFormat;  ///< as adjusted by validate()
  libcamera::Size size;
  unsigned stride = 0;
  unsigned frameSize = 0;
  unsigned bufferCount = 0;
  libcamera::StreamFormats offered;  ///< StreamConfiguration::formats(): for the refusal's message
};

/// A completed request, copied out of libcamera's Request and its one FrameBuffer's FrameMetadata.
struct Completion {
  std::uint64_t cookie = 0;  ///< the buffer index the request was queued with
  libcamera::Request::Status status = libcamera::Request::RequestComplete;
  libcamera::FrameMetadata::Status frameStatus = libcamera::FrameMetadata::FrameSuccess;
  std::uint32_t sequence = 0;
  std::uint64_t timestamp_ns = 0;   ///< FrameMetadata::timestamp
  std::vector<unsigned> bytesUsed;  ///< per plane
  libcamera::ControlList metadata;  ///< Request::metadata(): SensorTimestamp, ExposureTime, AnalogueGain, ...
};

class CameraHandle {
 public:
  virtual ~CameraHandle() = default;
  /// generateConfiguration({VideoRecording}) with the wish applied, then validate(). Not applied to the camera.
  [[nodiscard]] virtual StreamOutcome validate(const StreamWish& wish) = 0;
  /// Camera::configure() with the configuration validate() last returned; 0 or -errno.
  [[nodiscard]] virtual int configure() = 0;
  /// FrameBufferAllocator::allocate(stream): every buffer's planes, in order (the index is the request's cookie).
  [[nodiscard]] virtual Result<std::vector<std::vector<BufferPlane>>> allocate() = 0;
  virtual void setHandlers(std::function<void(Completion)> onComplete, std::function<void()> onDisconnect) = 0;
  /// Camera::start(controls or nullptr); 0 or -errno.
  [[nodiscard]] virtual int start(const libcamera::ControlList* controls) = 0;
  /// Re-uses the request of buffer `cookie`, merges `controls` into it and queues it; 0 or -errno.
  [[nodiscard]] virtual int queue(std::uint64_t cookie, const libcamera::ControlList& controls) = 0;
  /// Camera::stop(): pending requests complete as cancelled (the handlers see them) before it returns.
  virtual void stop() = 0;
};

class CameraBackend {
 public:
  virtual ~CameraBackend() = default;
  /// Every camera the backend sees, or why it could not look.
  [[nodiscard]] virtual Result<std::vector<CameraEntry>> cameras() = 0;
  /// Camera::acquire() of the camera with exactly this id; the error says why (busy, gone).
  [[nodiscard]] virtual Result<std::unique_ptr<CameraHandle>> acquire(const std::string& id) = 0;
};

/// libcamera itself: one CameraManager per process, shared by every handle while any is alive.
[[nodiscard]] std::shared_ptr<CameraBackend> libcameraBackend();

/// The camera `selector` names among `cameras`: an exact libcamera id; else the sensor model (imx219, IMX708:
/// case-insensitive) if one camera has it; else a part of the id (i2c@88000) if one camera's id contains it. An
/// empty selector takes the only camera. The error lists what there is.
[[nodiscard]] Result<CameraEntry> selectCamera(const std::vector<CameraEntry>& cameras, const std::string& selector);

/// "NV12 (320x240-1920x1080), YUYV (640x480, 1280x720)": what a camera offers, for messages.
[[nodiscard]] std::string describeOffer(const libcamera::StreamFormats& formats);

}  // namespace facelight::drivers::libcam
