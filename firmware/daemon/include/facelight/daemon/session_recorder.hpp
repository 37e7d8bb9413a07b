#pragma once
// The unit's own recorder (`facelightctl record start|stop`, the panel's record button): while facelightd runs, the
// camera frames it captures, its IMU samples, the button presses and the sources' fault events go into a recording
// (docs/recording-format.md) that `facelightd --replay` plays back as hardware — a session in the field becomes a
// hardware-in-the-loop test. facelight-record cannot do this while facelightd holds the cameras.
//
// The live path never waits for the disk: offer() copies the frame (its buffer goes back to the pool at once) into
// a queue bounded in bytes and returns; while the writer is behind, frames are left out of the recording and
// counted per stream (their sequence numbers leave the gap in the file, as a device's drops do). The writer thread
// exists only while a recording is open. The writer's refusals end the recording by themselves: a size or duration
// limit (the file is complete), a full disk (valid up to its last whole record), another I/O error.
//
// Threads: start, stop and status from any thread (diagnostics, panel); offer() from the capture, IMU and panel
// threads. The writer thread is this class's own.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <variant>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"
#include "facelight/core/sync.hpp"
#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/recording/format.hpp"
#include "facelight/drivers/recording/writer.hpp"

namespace facelight::daemon {

struct RecorderSettings {
  std::filesystem::path dir;  ///< where recordings go (empty: recording is off)
  /// Per recording: 0 = no limit. The unit's defaults (facelightd) keep a forgotten recording from filling the disk.
  drivers::recording::WriterLimits limits;
  std::size_t queueBytes = std::size_t{64} << 20;  ///< frame bytes waiting for the disk; beyond, frames are left out
  /// Free space a recording leaves on its disk (the journal, the system): refused to start below it, and its size
  /// limit is lowered to what is free above it at the start.
  std::uint64_t keepFreeBytes = std::uint64_t{512} << 20;
};

/// One recording as it stands (while open) or as it ended.
struct RecordingSummary {
  std::string file;
  bool open = false;  ///< still being written
  /// "open", then how it ended: "stopped", or the writer's refusal ("limit-reached", "disk-full", "failed").
  std::string state;
  std::string message;           ///< the writer's words for a refusal
  std::uint64_t limitBytes = 0;  ///< the size it may reach (0: none): the setting, or less where the disk is fuller
  std::uint64_t records = 0, bytes = 0, imuSamples = 0, gpioEvents = 0, sourceEvents = 0;
  std::map<std::string, std::uint64_t> frames;   ///< written, per stream
  std::map<std::string, std::uint64_t> dropped;  ///< left out while the writer was behind, per stream
  double seconds = 0;                            ///< sensor time between the first and the last stamped record
};

class SessionRecorder {
 public:
  explicit SessionRecorder(RecorderSettings settings) : settings_(std::move(settings)) {}
  ~SessionRecorder();  ///< stops an open recording (what is queued is written)
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  /// Creates `name` in the folder (never over an existing file; a bare file name, no folders) and starts writing,
  /// the session's `metadata` (a JSON object) first. Returns the file's path. Refused while one is open.
  [[nodiscard]] Result<std::string> start(const std::string& name, const std::string& metadata);
  /// Why `name` is no recording name (a bare file name of printable UTF-8 text, 1..255 bytes, no '/', not "." or
  /// ".."), with the name shown escaped; nothing if it is one.
  [[nodiscard]] static std::optional<std::string> badName(std::string_view name);
  /// The same into a given sink (tests: a slow or a full disk).
  [[nodiscard]] Result<std::string> start(std::unique_ptr<drivers::recording::ByteSink> sink,
                                          const std::string& metadata);
  /// Ends the recording: what is queued is written, the file synced and closed. Also collects one that ended by
  /// itself (a limit, a full disk). Refused when there is none.
  [[nodiscard]] Result<RecordingSummary> stop();
  /// The open recording, or the last one (nullopt before the first).
  [[nodiscard]] std::optional<RecordingSummary> status() const;
  /// Cheap (one relaxed load): the capture threads ask before building anything to offer.
  [[nodiscard]] bool recording() const { return accepting_.load(std::memory_order_relaxed); }
  [[nodiscard]] bool enabled() const { return !settings_.dir.empty(); }

  void offer(const drivers::Frame& frame);
  void offer(const ImuSample& sample);
  void offer(const GpioEvent& event);
  void offer(const drivers::recording::StreamEvent& event);

 private:
  struct OwnedFrame {
    drivers::FrameInfo info;
    std::vector<std::vector<std::uint8_t>> planes;  ///< each plane's bytesUsed, copied
    std::vector<std::uint32_t> strides;
  };
  using Item = std::variant<OwnedFrame, ImuSample, GpioEvent, drivers::recording::StreamEvent>;
  /// Refuses while a recording is open; joins one that ended by itself.
  [[nodiscard]] Status collectEnded() FL_REQUIRES(control_);
  [[nodiscard]] Result<std::string> begin(std::unique_ptr<drivers::recording::ByteSink> sink,
                                          const std::string& metadata, drivers::recording::WriterLimits limits)
      FL_REQUIRES(control_);
  void push(Item item, std::size_t bytes);
  /// Keeps a frame's plane buffers (up to a few) for the next copies.
  void recycle(OwnedFrame& f) FL_REQUIRES(m_);
  /// The writer thread: owns the writer (and through it the file) until the recording ends.
  void writeLoop(std::unique_ptr<drivers::recording::RecordingWriter> writer);

  RecorderSettings settings_;
  std::atomic<bool> accepting_{false};
  mutable Mutex m_;
  CondVar cv_;
  std::deque<std::pair<Item, std::size_t>> queue_ FL_GUARDED_BY(m_);
  std::size_t queuedBytes_ FL_GUARDED_BY(m_) = 0;
  bool closing_ FL_GUARDED_BY(m_) = false;
  std::optional<RecordingSummary> summary_ FL_GUARDED_BY(m_);
  std::optional<Timestamp> firstStamp_ FL_GUARDED_BY(m_), lastStamp_ FL_GUARDED_BY(m_);
  /// Plane buffers the writer is done with, for the next copies: a fresh 600 kB allocation per frame costs its
  /// page faults on the capture thread every time.
  std::vector<std::vector<std::uint8_t>> spare_ FL_GUARDED_BY(m_);
  Mutex control_;  ///< serialises start and stop (taken before m_, never inside it)
  std::thread thread_ FL_GUARDED_BY(control_);
};

}  // namespace facelight::daemon
