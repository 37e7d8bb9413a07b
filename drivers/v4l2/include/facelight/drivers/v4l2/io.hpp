#pragma once
// The system calls V4L2 capture makes, behind an interface, so that the same capture code runs against the kernel
// (linuxV4l2Io) and against a strict fake device backed by a recording (FakeV4l2Io). Calls return 0 / a value, or
// a NEGATIVE errno (kernel style: no global errno crosses the interface).
//
// Threads: implementations must allow ioctl() from several threads at once (a frame released on a consumer
// thread re-queues its buffer while the capture thread polls), as the kernel does.
#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

namespace facelight::drivers::v4l2 {

class V4l2Io {
 public:
  virtual ~V4l2Io() = default;
  /// Returns a descriptor >= 0 or -errno.
  [[nodiscard]] virtual int open(const std::string& path, int flags) = 0;
  virtual int close(int fd) = 0;
  /// Returns >= 0 or -errno (EINTR is retried by the caller).
  [[nodiscard]] virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  /// Maps a buffer; on failure returns nullptr and sets *err to the errno.
  [[nodiscard]] virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset, int* err) = 0;
  virtual int munmap(void* addr, std::size_t length) = 0;
  /// Returns the number of ready descriptors, 0 on timeout, or -errno.
  [[nodiscard]] virtual int poll(pollfd* fds, nfds_t count, int timeout_ms) = 0;
};

/// The real kernel calls.
[[nodiscard]] std::shared_ptr<V4l2Io> linuxV4l2Io();

/// Name of a V4L2 ioctl request for messages ("VIDIOC_QBUF").
[[nodiscard]] std::string ioctlName(unsigned long request);

}  // namespace facelight::drivers::v4l2
