#include <gpiod.h>

#include <cerrno>
#include <cstring>

#include "facelight/drivers/gpio.hpp"

namespace facelight::drivers {

namespace {

struct ChipCloser {
  void operator()(gpiod_chip* c) const { gpiod_chip_close(c); }  // also releases every requested line
};
using ChipPtr = std::unique_ptr<gpiod_chip, ChipCloser>;

Result<ChipPtr> openChip(const std::string& name) {
  gpiod_chip* c =
      name.find('/') != std::string::npos ? gpiod_chip_open(name.c_str()) : gpiod_chip_open_by_name(name.c_str());
  if (c == nullptr) {
    const int err = errno;
    std::string msg = "gpio: cannot open " + name + ": " + std::strerror(err);
    if (err == ENOENT) msg += " (no /dev/gpiochip* on this machine: no GPIO hardware or driver)";
    return makeError(msg);
  }
  return ChipPtr(c);
}

class LinuxGpioInputs final : public GpioInputs {
 public:
  LinuxGpioInputs(ChipPtr chip, std::vector<gpiod_line*> lines, std::string chipName)
      : chip_(std::move(chip)), lines_(std::move(lines)), chipName_(std::move(chipName)) {}

  Result<std::vector<RawEdge>> wait(Duration timeout) override {
    gpiod_line_bulk bulk;
    gpiod_line_bulk_init(&bulk);
    for (gpiod_line* l : lines_) gpiod_line_bulk_add(&bulk, l);
    gpiod_line_bulk ready;
    gpiod_line_bulk_init(&ready);
    const auto ns = std::max<std::int64_t>(0, timeout.count());
    const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    const int rc = gpiod_line_event_wait_bulk(&bulk, &ts, &ready);
    std::vector<RawEdge> edges;
    if (rc < 0) return makeError("gpio: " + chipName_ + ": waiting for edges failed: " + std::strerror(errno));
    if (rc == 0) return edges;
    for (unsigned i = 0; i < gpiod_line_bulk_num_lines(&ready); ++i) {
      gpiod_line* l = gpiod_line_bulk_get_line(&ready, i);
      gpiod_line_event ev{};
      if (gpiod_line_event_read(l, &ev) < 0) {
        return makeError("gpio: " + chipName_ + " line " + std::to_string(gpiod_line_offset(l)) +
                         ": reading the edge event failed: " + std::strerror(errno));
      }
      std::size_t index = 0;
      while (index < lines_.size() && lines_[index] != l) ++index;
      edges.push_back(RawEdge{Timestamp{std::chrono::seconds(ev.ts.tv_sec) + std::chrono::nanoseconds(ev.ts.tv_nsec)},
                              index,
                              ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE ? GpioEdge::Rising : GpioEdge::Falling});
    }
    return edges;
  }

  Result<bool> level(std::size_t index) override {
    if (index >= lines_.size()) return makeError("gpio: " + chipName_ + ": no input #" + std::to_string(index));
    const int v = gpiod_line_get_value(lines_[index]);
    if (v < 0) return makeError("gpio: " + chipName_ + ": reading line level failed: " + std::strerror(errno));
    return v != 0;
  }
  std::size_t count() const override { return lines_.size(); }

 private:
  ChipPtr chip_;
  std::vector<gpiod_line*> lines_;  // owned by chip_
  std::string chipName_;
};

class LinuxGpioOutput final : public GpioOutput {
 public:
  LinuxGpioOutput(ChipPtr chip, gpiod_line* line, std::string what)
      : chip_(std::move(chip)), line_(line), what_(std::move(what)) {}
  Status set(bool high) override {
    if (gpiod_line_set_value(line_, high ? 1 : 0) < 0) {
      return makeError("gpio: " + what_ + ": set value failed: " + std::strerror(errno));
    }
    return {};
  }

 private:
  ChipPtr chip_;
  gpiod_line* line_;  // owned by chip_
  std::string what_;
};

}  // namespace

Result<unsigned> findLinuxGpioLine(const std::string& chip, const std::string& lineName) {
  auto c = openChip(chip);
  if (!c) return c.error();
  gpiod_line* l = gpiod_chip_find_line(c->get(), lineName.c_str());
  if (l == nullptr)
    return makeError("gpio: " + chip + ": no line named '" + lineName + "' (gpioinfo " + chip + " lists them)");
  return gpiod_line_offset(l);
}

Result<std::unique_ptr<GpioInputs>> openLinuxGpioInputs(const GpioLineRequest& req) {
  if (req.offsets.empty()) return makeError("gpio: " + req.chip + ": no input lines requested");
  auto chip = openChip(req.chip);
  if (!chip) return chip.error();
  std::vector<gpiod_line*> lines;
  for (unsigned off : req.offsets) {
    gpiod_line* l = gpiod_chip_get_line(chip->get(), off);
    if (l == nullptr) {
      return makeError("gpio: " + req.chip + ": no line " + std::to_string(off) + ": " + std::strerror(errno));
    }
    const int flags = req.pullUp ? GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP : 0;
    if (gpiod_line_request_both_edges_events_flags(l, req.consumer.c_str(), flags) < 0) {
      return makeError("gpio: " + req.chip + " line " + std::to_string(off) +
                       ": edge-event request failed (busy?): " + std::strerror(errno));
    }
    lines.push_back(l);
  }
  return std::unique_ptr<GpioInputs>(new LinuxGpioInputs(std::move(*chip), std::move(lines), req.chip));
}

Result<std::unique_ptr<GpioOutput>> openLinuxGpioOutput(const std::string& chipName, unsigned offset, bool initial,
                                                        const std::string& consumer) {
  auto chip = openChip(chipName);
  if (!chip) return chip.error();
  gpiod_line* l = gpiod_chip_get_line(chip->get(), offset);
  const std::string what = chipName + " line " + std::to_string(offset);
  if (l == nullptr) return makeError("gpio: " + what + ": no such line: " + std::strerror(errno));
  if (gpiod_line_request_output(l, consumer.c_str(), initial ? 1 : 0) < 0) {
    return makeError("gpio: " + what + ": output request failed (busy?): " + std::strerror(errno));
  }
  return std::unique_ptr<GpioOutput>(new LinuxGpioOutput(std::move(*chip), l, what));
}

}  // namespace facelight::drivers
