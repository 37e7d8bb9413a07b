#pragma once
// A fake V4L2 capture device behind the V4l2Io interface, backed by recorded (or synthetic) frames, so the real
// V4l2Capture code runs in CI. It enforces the ioctl state machine the way videobuf2 and the V4L2 control framework
// do, returning the errno a real driver returns:
//   - EINVAL: a buffer type that is not the device's, a memory type other than MMAP, QUERYBUF/QBUF/EXPBUF/DQBUF of
//     an index >= the REQBUFS count, QBUF of a buffer already queued (vb2: "not in dequeued state"), DQBUF or
//     STREAMON with no buffers / DQBUF while not streaming, a multi-planar call without its plane array, mmap of an
//     offset that is no buffer's or longer than it, mmap without MAP_SHARED, an unknown control, a menu value the
//     menu lacks, an unknown ioctl (ENOTTY).
//   - EBUSY: S_FMT or REQBUFS(n) while buffers exist / streaming, REQBUFS(0) while buffers are still mapped,
//     queue calls from a file handle that does not own the buffers.
//   - EAGAIN: DQBUF on an O_NONBLOCK handle with nothing done.
//   - ENODEV: every call on a handle of a device that was unplugged (open then fails with ENOENT until replug).
// S_FMT/TRY_FMT never fail for an unknown pixel format: like real drivers they substitute the one they have, with
// the recorded size and stride; integer controls are clamped to their range.
//
// Buffers are memfds, so mmap gives real shared memory and VIDIOC_EXPBUF real dmabuf-like descriptors.
// Frames carry the recorded stamps (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC), sequence numbers and bytes, so
// record -> fake device -> capture -> record is bit-exact. Thread-safe (one mutex).
#include <chrono>
#include <cstdint>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/v4l2/io.hpp"

namespace facelight::drivers::v4l2 {

/// Faults, by index of the frame in the feed (0-based, counted over loops).
struct FakeFaults {
  std::set<std::size_t> drop;     ///< never delivered: a gap in the sequence numbers
  std::set<std::size_t> corrupt;  ///< delivered damaged: MJPEG loses its SOI marker, raw frames get BUF_FLAG_ERROR
  std::set<std::size_t> reorder;  ///< delivered with the stamp of the frame before it minus 1 ms
  std::optional<std::size_t> stallBefore;   ///< deliver nothing from this frame on, until STREAMOFF/STREAMON
  bool stallSurvivesRestart = false;        ///< a dead sensor: restarts do not help
  std::optional<std::size_t> unplugBefore;  ///< the device disappears when this frame would be delivered
};

struct FakeDeviceConfig {
  std::string path = "/dev/video-fake0";
  std::string card = "facelight fake camera";
  bool multiplanar = false;  ///< offer the multi-planar API (required for two-plane feeds such as NM12)
  bool paced = false;        ///< frames become ready spaced by their recorded stamps (else at once)
  bool loop = false;         ///< after the last frame start again (stamps and sequence keep increasing)
  std::uint32_t maxBuffers = 8;
  FakeFaults faults;
};

struct FakeDeviceStats {
  std::uint64_t delivered = 0;
  std::uint64_t ioctls = 0;
  std::vector<std::string> rejected;  ///< "VIDIOC_QBUF: EINVAL (buffer 2 is already queued)" — for tests
};

class FakeV4l2Io final : public V4l2Io {
 public:
  /// A device that plays one stream of a recording.
  [[nodiscard]] static Result<std::shared_ptr<FakeV4l2Io>> fromRecording(
      std::shared_ptr<const recording::RecordingReader> reader, std::string stream, FakeDeviceConfig config);
  /// A device that plays frames held in memory.
  [[nodiscard]] static Result<std::shared_ptr<FakeV4l2Io>> fromFrames(std::vector<recording::OwnedFrame> frames,
                                                                      FakeDeviceConfig config);
  ~FakeV4l2Io() override;

  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset, int* err) override;
  int munmap(void* addr, std::size_t length) override;
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override;

  void unplug();  ///< the device goes away now
  void replug();  ///< it comes back (a new instance: no buffers, not streaming; the feed continues)
  [[nodiscard]] FakeDeviceStats stats() const;
  [[nodiscard]] const FrameFormat& feedFormat() const { return format_; }
  [[nodiscard]] std::size_t feedSize() const { return feed_.size(); }

  struct Impl;

 private:
  struct FeedFrame {
    FrameInfo info;
    std::vector<std::span<const std::uint8_t>> planes;
  };
  FakeV4l2Io() = default;
  Status init(FakeDeviceConfig config);
  [[nodiscard]] std::size_t nplanesOf() const;
  std::shared_ptr<const void> keepAlive_;
  std::vector<FeedFrame> feed_;
  FrameFormat format_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facelight::drivers::v4l2
