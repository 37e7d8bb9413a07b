#pragma once
// A recording sink that counts bytes and keeps none: the writer's (or a recorder's) own cost, no storage.
#include <cstdint>
#include <span>
#include <string>

#include "facelight/drivers/recording/writer.hpp"

namespace facelight::drivers::recording {

class NullSink final : public ByteSink {
 public:
  Status append(std::span<const iovec> iov) override {
    for (const iovec& v : iov) size_ += v.iov_len;
    return {};
  }
  int lastErrno() const override { return 0; }
  Status sync() override { return {}; }
  std::uint64_t size() const override { return size_; }
  std::string name() const override { return "null"; }

 private:
  std::uint64_t size_ = 0;
};

}  // namespace facelight::drivers::recording
