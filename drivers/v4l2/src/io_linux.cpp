#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

#include "facelight/drivers/v4l2/io.hpp"

namespace facelight::drivers::v4l2 {

namespace {
class LinuxV4l2Io final : public V4l2Io {
 public:
  int open(const std::string& path, int flags) override {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    return fd < 0 ? -errno : fd;
  }
  int close(int fd) override { return ::close(fd) == 0 ? 0 : -errno; }
  int ioctl(int fd, unsigned long request, void* arg) override {
    const int r = ::ioctl(fd, request, arg);
    return r < 0 ? -errno : r;
  }
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset, int* err) override {
    void* p = ::mmap(nullptr, length, prot, flags, fd, offset);
    if (p == MAP_FAILED) {
      *err = errno;
      return nullptr;
    }
    return p;
  }
  int munmap(void* addr, std::size_t length) override { return ::munmap(addr, length) == 0 ? 0 : -errno; }
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override {
    const int r = ::poll(fds, count, timeout_ms);
    return r < 0 ? -errno : r;
  }
};
}  // namespace

std::shared_ptr<V4l2Io> linuxV4l2Io() { return std::make_shared<LinuxV4l2Io>(); }

std::string ioctlName(unsigned long request) {
  switch (request) {
    case VIDIOC_QUERYCAP: return "VIDIOC_QUERYCAP";
    case VIDIOC_ENUM_FMT: return "VIDIOC_ENUM_FMT";
    case VIDIOC_G_FMT: return "VIDIOC_G_FMT";
    case VIDIOC_S_FMT: return "VIDIOC_S_FMT";
    case VIDIOC_TRY_FMT: return "VIDIOC_TRY_FMT";
    case VIDIOC_REQBUFS: return "VIDIOC_REQBUFS";
    case VIDIOC_QUERYBUF: return "VIDIOC_QUERYBUF";
    case VIDIOC_EXPBUF: return "VIDIOC_EXPBUF";
    case VIDIOC_QBUF: return "VIDIOC_QBUF";
    case VIDIOC_DQBUF: return "VIDIOC_DQBUF";
    case VIDIOC_STREAMON: return "VIDIOC_STREAMON";
    case VIDIOC_STREAMOFF: return "VIDIOC_STREAMOFF";
    case VIDIOC_G_PARM: return "VIDIOC_G_PARM";
    case VIDIOC_S_PARM: return "VIDIOC_S_PARM";
    case VIDIOC_QUERYCTRL: return "VIDIOC_QUERYCTRL";
    case VIDIOC_G_CTRL: return "VIDIOC_G_CTRL";
    case VIDIOC_S_CTRL: return "VIDIOC_S_CTRL";
    case VIDIOC_G_EXT_CTRLS: return "VIDIOC_G_EXT_CTRLS";
    case VIDIOC_S_EXT_CTRLS: return "VIDIOC_S_EXT_CTRLS";
    case VIDIOC_ENUM_FRAMESIZES: return "VIDIOC_ENUM_FRAMESIZES";
    case VIDIOC_ENUM_FRAMEINTERVALS: return "VIDIOC_ENUM_FRAMEINTERVALS";
    default:
      return "ioctl 0x" + [&] {
        static const char* hex = "0123456789abcdef";
        std::string s;
        for (int i = 28; i >= 0; i -= 4) s += hex[(request >> i) & 0xf];
        return s;
      }();
  }
}

}  // namespace facelight::drivers::v4l2
