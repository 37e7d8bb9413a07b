#pragma once
// The camera interface every backend implements (V4L2, libcamera, replay of a recording), and the frame handle it
// hands out (DESIGN.md §4): a reference-counted handle whose last release re-queues the buffer it borrows, so a
// fixed buffer pool is the back-pressure of the frame path.
//
// Threads: a FrameSource is driven by ONE capture thread (start, next, stop, setControls). Frame handles may be
// copied to, read from and released on any thread. stats() and takeEvents() may be called from any thread.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/core/sync.hpp"

namespace facelight::drivers {

// ---- frame format descriptor ------------------------------------------------------------------------------------

/// A V4L2 fourcc code (little-endian "abcd"), the same numbers as <linux/videodev2.h>.
[[nodiscard]] constexpr std::uint32_t makeFourcc(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24);
}
namespace fourcc {
inline constexpr std::uint32_t kYuyv = makeFourcc('Y', 'U', 'Y', 'V');
inline constexpr std::uint32_t kMjpeg = makeFourcc('M', 'J', 'P', 'G');
inline constexpr std::uint32_t kJpeg = makeFourcc('J', 'P', 'E', 'G');
inline constexpr std::uint32_t kNv12 = makeFourcc('N', 'V', '1', '2');   ///< one buffer, UV after Y
inline constexpr std::uint32_t kNv12M = makeFourcc('N', 'M', '1', '2');  ///< two planes (multi-planar API)
inline constexpr std::uint32_t kGrey = makeFourcc('G', 'R', 'E', 'Y');
inline constexpr std::uint32_t kRgb24 = makeFourcc('R', 'G', 'B', '3');
inline constexpr std::uint32_t kBgr24 = makeFourcc('B', 'G', 'R', '3');
}  // namespace fourcc

[[nodiscard]] std::string fourccToString(std::uint32_t code);
/// The core PixelFormat of a raw fourcc; nullopt for compressed (MJPEG) or unknown codes.
[[nodiscard]] std::optional<PixelFormat> pixelFormatOf(std::uint32_t code);
/// The fourcc for a core PixelFormat (single-buffer layout).
[[nodiscard]] std::uint32_t fourccOf(PixelFormat f);
[[nodiscard]] bool isCompressed(std::uint32_t code);

struct PlaneLayout {
  std::uint32_t stride = 0;  ///< bytes per row (0 for compressed data)
  std::uint32_t size = 0;    ///< bytes the plane may hold (sizeimage)
  friend bool operator==(const PlaneLayout&, const PlaneLayout&) = default;
};

/// What a stream delivers: fourcc, size and every plane's stride and size, as negotiated with the device.
struct FrameFormat {
  std::uint32_t fourcc = 0;
  int width = 0;
  int height = 0;
  std::vector<PlaneLayout> planes;  ///< 1 for packed/single-buffer formats, 2 for NV12M
  friend bool operator==(const FrameFormat&, const FrameFormat&) = default;

  [[nodiscard]] std::string describe() const;  ///< "YUYV 640x480 stride 1280"
  /// Rejects zero sizes, missing planes, a stride shorter than a row, a plane too small for its rows.
  [[nodiscard]] Status validate() const;
};

/// Minimum bytes per row and rows of each plane for a raw format (empty for compressed / unknown formats).
struct PlaneGeometry {
  std::uint32_t rowBytes = 0;
  std::uint32_t rows = 0;
};
[[nodiscard]] std::vector<PlaneGeometry> planeGeometry(std::uint32_t fourcc, int width, int height);

// ---- per-frame metadata -----------------------------------------------------------------------------------------

/// Sensor controls in force for one frame, read with the frame (absolute light intensity needs them).
struct FrameControls {
  std::optional<std::int32_t> exposure_us;     ///< exposure time, microseconds
  std::optional<double> analogueGain;          ///< linear gain (1.0 = unity), or the device's raw gain units
  std::optional<std::int32_t> whiteBalance_K;  ///< white-balance colour temperature, kelvin
  std::optional<bool> autoExposure;
  std::optional<bool> autoWhiteBalance;
  friend bool operator==(const FrameControls&, const FrameControls&) = default;
};

/// Controls to apply: nullopt leaves a control alone; `autoExposure = true` ignores exposure_us/gain.
struct ControlSettings {
  std::optional<bool> autoExposure;
  std::optional<std::int32_t> exposure_us;
  std::optional<std::int32_t> gain;  ///< device units (V4L2_CID_GAIN / ANALOGUE_GAIN)
  std::optional<bool> autoWhiteBalance;
  std::optional<std::int32_t> whiteBalance_K;
};

struct FramePlane {
  const std::uint8_t* data = nullptr;
  std::size_t bytesUsed = 0;  ///< payload bytes the device wrote (a compressed frame is shorter than `size`)
  std::uint32_t stride = 0;
  int dmabufFd = -1;  ///< exported dmabuf (VIDIOC_EXPBUF) for zero-copy import, -1 if none; borrowed
  std::size_t dmabufOffset = 0;
};

inline constexpr std::uint32_t kFrameFlagError = 1u << 0;  ///< the device flagged the buffer (V4L2_BUF_FLAG_ERROR)

struct FrameInfo {
  std::string stream;  ///< "front", "back", or the device path
  FrameFormat format;
  Timestamp stamp;             ///< CLOCK_MONOTONIC time of the first pixel / buffer start (driver timestamp)
  std::uint32_t sequence = 0;  ///< the device's frame counter; gaps are dropped frames
  FrameControls controls;
  std::uint32_t flags = 0;
};

/// A reference-counted frame. Copies share the buffer; when the last copy goes, the release action runs once (it
/// re-queues the V4L2 buffer or returns the slot to the pool). The planes stay valid while any copy lives.
class Frame {
 public:
  Frame() = default;
  /// `keepAlive` is held by the frame (the buffer set, the mapped file); `release` runs when the last copy goes.
  [[nodiscard]] static Frame make(FrameInfo info, std::vector<FramePlane> planes, std::function<void()> release,
                                  std::shared_ptr<const void> keepAlive = nullptr);

  [[nodiscard]] bool valid() const { return h_ != nullptr; }
  explicit operator bool() const { return valid(); }
  void reset() { h_.reset(); }
  [[nodiscard]] long useCount() const { return h_.use_count(); }

  [[nodiscard]] const FrameInfo& info() const { return h_->info; }
  [[nodiscard]] const FrameFormat& format() const { return h_->info.format; }
  [[nodiscard]] Timestamp stamp() const { return h_->info.stamp; }
  [[nodiscard]] std::uint32_t sequence() const { return h_->info.sequence; }
  [[nodiscard]] const FrameControls& controls() const { return h_->info.controls; }
  [[nodiscard]] const std::vector<FramePlane>& planes() const { return h_->planes; }
  /// A view of a raw frame (NV12 needs its UV plane right after Y). Compressed frames are refused.
  [[nodiscard]] Result<ImageView> image() const;

 private:
  struct Holder {
    FrameInfo info;
    std::vector<FramePlane> planes;
    std::function<void()> release;
    std::shared_ptr<const void> keepAlive;
    Holder() = default;
    Holder(const Holder&) = delete;
    Holder& operator=(const Holder&) = delete;
    ~Holder() {
      if (release) release();
    }
  };
  std::shared_ptr<const Holder> h_;
};

// ---- events and counters ----------------------------------------------------------------------------------------

enum class SourceEventKind : std::uint8_t {
  FrameDropped,        ///< a gap in sequence numbers (count = frames lost)
  Stall,               ///< no frame within the dequeue watchdog
  StreamRestarted,     ///< STREAMOFF/STREAMON after a stall
  Disconnected,        ///< ENODEV / POLLERR: the device went away
  Reconnected,         ///< the device came back and streams again
  CorruptFrame,        ///< a frame failed its check (flagged by the driver, or bad MJPEG markers); skipped
  TimestampReordered,  ///< a frame stamped earlier than its predecessor; delivered, counted
  PoolExhausted,       ///< every buffer was held by consumers: the producer waited (back-pressure)
  EndOfStream,         ///< a replay reached its end
};
[[nodiscard]] std::string_view toString(SourceEventKind k);

struct SourceEvent {
  SourceEventKind kind = SourceEventKind::FrameDropped;
  Timestamp stamp;          ///< frame stamp where one exists, else CLOCK_MONOTONIC now
  std::uint64_t count = 1;  ///< frames lost for FrameDropped, 1 otherwise
  std::string detail;       ///< names the device and the reason
};

struct FrameSourceStats {
  std::uint64_t frames = 0;  ///< frames delivered
  std::uint64_t dropped = 0;
  std::uint64_t stalls = 0;
  std::uint64_t restarts = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t reconnects = 0;
  std::uint64_t corrupt = 0;
  std::uint64_t reordered = 0;
  std::uint64_t poolExhausted = 0;
};

/// Counts and queues events (bounded: the oldest are dropped past `capacity`, counters never are). Thread-safe.
class EventLog {
 public:
  explicit EventLog(std::size_t capacity = 256) : capacity_(capacity) {}
  void record(SourceEvent e);
  void countFrame();
  [[nodiscard]] FrameSourceStats stats() const;
  [[nodiscard]] std::vector<SourceEvent> take();

 private:
  mutable Mutex mutex_;
  std::size_t capacity_;
  std::vector<SourceEvent> events_ FL_GUARDED_BY(mutex_);
  FrameSourceStats stats_ FL_GUARDED_BY(mutex_);
};

/// Watches sequence numbers and stamps of one stream: gaps become FrameDropped, backwards stamps TimestampReordered.
class SequenceTracker {
 public:
  void reset() { have_ = false; }
  /// Returns the number of frames missing before this one (0 if none); records events in `log`.
  std::uint64_t observe(std::uint32_t sequence, Timestamp stamp, const std::string& who, EventLog& log);

 private:
  bool have_ = false;
  std::uint32_t lastSeq_ = 0;
  Timestamp lastStamp_;
};

// ---- the interface ----------------------------------------------------------------------------------------------

enum class NextStatus : std::uint8_t {
  Frame,         ///< `frame` holds a frame
  Timeout,       ///< nothing within the timeout (the watchdog may have restarted the stream; see events)
  EndOfStream,   ///< a replay ended
  Disconnected,  ///< the device is gone; later calls try to reopen it
  Failed,        ///< unrecoverable; `message` says why
};

struct NextFrame {
  NextStatus status = NextStatus::Timeout;
  Frame frame;
  std::string message;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Opens/negotiates/allocates/streams. After success, format() is the negotiated format.
  [[nodiscard]] virtual Status start() = 0;
  /// Stops streaming. Frames still held stay readable; their buffers are not re-queued.
  virtual void stop() = 0;
  /// Waits up to `timeout` for the next frame.
  [[nodiscard]] virtual NextFrame next(std::chrono::milliseconds timeout) = 0;
  [[nodiscard]] virtual Status setControls(const ControlSettings& settings) = 0;
  [[nodiscard]] virtual const FrameFormat& format() const = 0;
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual FrameSourceStats stats() const = 0;
  [[nodiscard]] virtual std::vector<SourceEvent> takeEvents() = 0;
};

/// CLOCK_MONOTONIC now, as a Timestamp (for events that have no frame stamp).
[[nodiscard]] Timestamp monotonicNow();

}  // namespace facelight::drivers
