#pragma once
// facelightd's worker threads (DESIGN.md §4), built from interfaces so a recording drives them exactly as the
// hardware does (hardware-in-the-loop replay):
//
//   capture thread    FrameSource::next → depth-1 mailbox (the newest frame; a replaced one is counted as dropped,
//                     or, lossless for fast replays, the capture waits for the slot to empty)
//   IMU thread        ImuSource::next → AHRS (motion::update) → orientation history (stamped samples)
//   estimation thread mailbox → waits until the orientation history covers the frame's stamp (bounded) →
//                     FrontPath::process (face, light, world, sun) → the latest result + the caller's sink
//   back capture      (with a back source) FrameSource::next → its own depth-1 mailbox
//   render thread     (with a back source) creates the BackStage on itself (the EGL context is per thread), then
//                     back mailbox → the front light at the back frame's stamp (LightHold: paired by stamp, held
//                     for a face missed a moment, turned by the device's rotation since; a lossless replay
//                     waits for the front to pass the stamp) →
//                     BackStage::process (marker, light into the marker frame, draw, present) → the latest back result
//
// READY (ready()): the first estimate is out and, with a back path, the first frame has been shown.
// Every worker beats its heartbeat once per loop turn (Heartbeats); the supervisor (facelightd's main thread) turns
// them into watchdog pings and STATUS. Stop: requestStop() sets an atomic flag and closes the mailbox; every
// blocking call in a worker has a timeout (pollTimeout), so each loop sees the flag within one turn.
//
// Threads: start/requestStop/join from the supervisor; statusJson/handleRequest/latest/health from any thread.
#include <atomic>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "facelight/core/sync.hpp"
#include "facelight/daemon/back_stage.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/daemon/health.hpp"
#include "facelight/daemon/light_hold.hpp"
#include "facelight/daemon/panel.hpp"
#include "facelight/daemon/session_recorder.hpp"
#include "facelight/daemon/wall_clock.hpp"
#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/imu_source.hpp"
#include "facelight/drivers/mailbox.hpp"
#include "facelight/motion/ahrs.hpp"
#include "facelight/motion/orientation_history.hpp"

namespace facelight::daemon {

/// One estimate as the diagnostics and the --log-json lines give it: stamp, sequence, face, the lights in the camera
/// and (when known) in ENU with azimuth and elevation, timings, head, sun verdict.
[[nodiscard]] nlohmann::json estimateJson(const FrontResult& r);

/// A frame's picture: its own planes, or (MJPEG) decoded into `decoded`, in colour (BGR) or gray. With `convertYuv`
/// (and colour), a YUV frame (YUYV, NV12) is converted into `decoded` as BGR (OpenCV's BT.601 limited range, what UVC
/// and libcamera's YUV carry); otherwise a YUV frame is its own view (the face reads its luma, the renderer uploads
/// it as it is). An empty view (data null): unreadable — a corrupt JPEG, a short or odd-height NV12.
[[nodiscard]] ImageView frameView(const drivers::Frame& frame, cv::Mat& decoded, bool colour, bool convertYuv);

struct Site {
  double latitude_deg = 0;   ///< geodetic, north positive
  double longitude_deg = 0;  ///< east positive
  double elevation_m = 0;
};

struct DaemonSettings {
  motion::AhrsSettings ahrs;
  std::size_t orientationCapacity = 4096;  ///< IMU samples kept for interpolation (~20 s at 200 Hz)
  Duration maxExtrapolation = std::chrono::milliseconds(50);
  /// How long a frame waits for the IMU to pass its stamp before it is read without the newest samples.
  Duration orientationWait = std::chrono::milliseconds(100);
  /// 1-σ orientation error the frame chain carries into the world directions (facelight-imueval's field walk:
  /// tilt well under 1°, heading a few degrees until the compass is checked against the sun).
  double tiltSigma_deg = 1.0;
  double headingSigma_deg = 5.0;
  std::optional<Site> site;              ///< with `clock`: the astronomical sun is fused with the face's
  std::optional<WallClock> clock;        ///< UTC of a frame stamp
  std::uint64_t stopAfterEstimates = 0;  ///< 0: until stopped (a replay: until its end)
  Duration heartbeatMaxAge = std::chrono::seconds(3);
  std::chrono::milliseconds pollTimeout{100};
  /// Every frame reaches the estimator: the capture thread waits for the mailbox to empty instead of replacing
  /// its frame. For recordings replayed as fast as possible (bit-reproducible runs); live, the newest frame wins.
  /// With losslessFrames, the IMU thread also keeps within this of the newest frame asked about, so a fast replay
  /// of a long recording does not run its IMU past what the orientation history holds.
  Duration losslessImuLead = std::chrono::seconds(1);
  /// With losslessFrames and a back path, the front keeps within this of the newest back frame the render thread has
  /// asked about (its LightHold keeps 10 s): a fast replay's front runs ~4x faster than the back path draws.
  Duration losslessBackLead = std::chrono::seconds(2);
  bool losslessFrames = false;
  /// Which front estimate lights a back frame (paired by stamp, held while the face is missed for a moment).
  LightHoldSettings lightHold;
  /// With losslessFrames, every wait that makes the replay's result independent of thread speed (a back frame for
  /// the front to read past its stamp, a front frame for the IMU to pass its stamp) is bounded by this, not by the
  /// live bounds (orientationWait): the waits end as soon as what they wait for happens or its stream ends, so the
  /// bound only guards against a hung thread. A first frame under the sanitizers on a busy CI machine took > 2 s.
  Duration losslessWait = std::chrono::seconds(60);
  std::string imuUnavailable;  ///< why there is no IMU source (reported in the status), if there is none
  /// The quality preset the paths were set up with (quality_preset.hpp), reported in the status as `preset`.
  std::string preset = "default";
  /// Where a `snapshot` request writes front.png (empty: snapshots are refused), and how long the request waits for
  /// the estimation thread to draw its next frame.
  std::filesystem::path snapshotDir;
  Duration snapshotWait = std::chrono::seconds(2);
  /// `record start|stop` (and the record button): the session into recorder.dir (empty: refused). The metadata
  /// (board, site, ...) goes into each recording's first record, with when it started.
  RecorderSettings recorder;
  nlohmann::json recordingMetadata = nlohmann::json::object();
  /// Called on the render thread with each back frame's log line (backLogJson; facelightd's --log-json), when set.
  std::function<void(const nlohmann::json&)> backLog;
  /// The CLOCK_MONOTONIC time a frame stamped `s` was delivered (live: s; a paced replay: through its epoch), for the
  /// back frames' stamp → presented latency. Unset (a fast replay): no latency is measured.
  std::function<std::optional<Timestamp>(Timestamp)> deliveredAt;
};

/// One back frame as the log gives it (`"kind": "back"`, docs/field-session.md): the marker's pose (the camera in the
/// marker frame), the drawn sun in the marker and the device frames (through the board's back mount), the face
/// light's age, the stage's ms, and `latency_ms` when known.
[[nodiscard]] nlohmann::json backLogJson(const BackResult& r, const Iso3& T_device_back,
                                         std::optional<double> lightAge_ms, std::optional<double> latency_ms);

struct DaemonSources {
  std::unique_ptr<drivers::FrameSource> front;
  std::unique_ptr<drivers::ImuSource> imu;  ///< may be null: then lights stay in the front-camera frame
  /// The back camera and the stage that draws over it (both or neither): the stage is made on the render thread.
  std::unique_ptr<drivers::FrameSource> back;
  std::function<Result<std::unique_ptr<BackStage>>()> makeBackStage;
};

class Daemon {
 public:
  /// Called on the estimation thread with every result (the JSON log, tests). Must not block for long.
  using Sink = std::function<void(const FrontResult&)>;

  Daemon(DaemonSources sources, std::unique_ptr<FrontPath> front, DaemonSettings settings, Sink sink = {});
  ~Daemon();  ///< requestStop + join
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Starts the front source and the workers. An error (the camera cannot stream) starts nothing.
  [[nodiscard]] Status start();
  void requestStop();
  void join();
  /// True once the workers have nothing left to do (a replay ended, the estimate limit was reached) or a stop
  /// was requested.
  [[nodiscard]] bool finished() const { return finished_.load(); }
  /// A worker failed for good (the camera reported Failed): the supervisor should let systemd restart us.
  [[nodiscard]] std::optional<std::string> fatal() const;

  [[nodiscard]] HealthVerdict health(Timestamp now) const;
  /// Any thread: the estimation thread forgets the learnt user before its next frame (the calibrate button).
  void forgetUser() { forgetUser_ = true; }
  /// The panel's view of the daemon (panel.hpp).
  [[nodiscard]] PanelState panelState(Timestamp now) const;
  [[nodiscard]] std::uint64_t estimates() const { return estimates_.load(); }
  /// Back frames shown so far (0 without a back path).
  [[nodiscard]] std::uint64_t framesShown() const { return shown_.load(); }
  /// READY for systemd and the panel: the first estimate is out and, with a back path, the first frame shown.
  [[nodiscard]] bool ready() const { return estimates_.load() > 0 && (!sources_.back || shown_.load() > 0); }
  [[nodiscard]] std::optional<BackResult> latestBack() const;
  [[nodiscard]] std::optional<FrontResult> latest() const;
  /// The diagnostics protocol: "status" (everything), "light" (the newest estimate), "ping",
  /// "snapshot" (the next front frame drawn with its face and light into snapshotDir/front.png, and with a back path
  /// the next frame as drawn into back.png; waits up to snapshotWait for them), "record start [NAME]", "record stop",
  /// "record" (the session's frames, IMU samples, button presses and source events into recorder.dir/NAME, default
  /// session-<UTC>.flrec; replayable by facelightd --replay).
  [[nodiscard]] std::string handleRequest(std::string_view request);
  /// The record button: starts a recording, or stops the open one. The answer as `record start|stop` gives it.
  [[nodiscard]] std::string toggleRecording();
  /// Any thread (the panel): a button press, for the recording.
  void noteGpio(const GpioEvent& e) { recorder_.offer(e); }
  [[nodiscard]] std::optional<RecordingSummary> recording() const { return recorder_.status(); }
  [[nodiscard]] std::string statusJson() const;

 private:
  void captureLoop(drivers::FrameSource& src, drivers::LatestMailbox<drivers::Frame>& box, std::size_t beat,
                   std::atomic<bool>& ended, const char* which);
  void imuLoop();
  void estimateLoop();
  void renderLoop();
  /// One frame taken from a mailbox and not yet done with (framesInHand_): finishIfDone waits until none is, so
  /// "finished" means every frame taken was also counted. Adopts the count take() made; gives it back when it dies.
  class InHand {
   public:
    explicit InHand(std::atomic<int>* count) : count_(count) {}
    InHand(InHand&& other) noexcept : count_(std::exchange(other.count_, nullptr)) {}
    InHand(const InHand&) = delete;
    InHand& operator=(const InHand&) = delete;
    InHand& operator=(InHand&&) = delete;
    ~InHand() { release(); }
    void release() {
      if (count_) count_->fetch_sub(1);
      count_ = nullptr;
    }

   private:
    std::atomic<int>* count_;
  };
  struct TakenFrame {
    std::optional<drivers::Frame> frame;
    ImageView view;
    InHand hand;  ///< the loop turn's: declared in the loop, it ends after the frame's results are counted
  };
  /// A consumer loop's turn: the newest frame and its picture (MJPEG decoded into `decoded`, gray or colour), or
  /// nothing this turn — none came (the loop beats; finished once its source ended and all was read) or it was
  /// unreadable (counted under stateMutex_, in backUnreadable_ when `back`, else unreadable_). The back decodes
  /// MJPEG in colour (the renderer draws the picture; YUV stays as it is); the front, with `colour` (a colour front
  /// camera: the light's colour), decodes and converts YUV to BGR, else reads gray (the face).
  std::optional<TakenFrame> takeFrame(drivers::LatestMailbox<drivers::Frame>& box, std::size_t beat,
                                      const std::atomic<bool>& ended, cv::Mat& decoded, bool back, bool colour);
  std::optional<geo::DeviceOrientation> orientationAt(Timestamp t);
  /// The orientation history at t as it stands (no waiting): for the render thread's held lights.
  std::optional<Quat> orientationHeld(Timestamp t) const;
  void noteEvent(std::string text);
  void finishIfDone();
  void markFrontDrained();
  std::string snapshot();
  std::string record(std::string_view args);
  struct Snapshot {
    cv::Mat image;  ///< BGR: drawFrontSnapshot, or the back frame as drawn
    Timestamp stamp;
    std::uint32_t sequence = 0;
    std::string caption;
    std::string error;  ///< the frame could not be drawn
  };
  /// The estimation (front) or render (back) thread's drawn snapshot, for the waiting request.
  void publishSnapshot(bool back, Snapshot shot);

  DaemonSources sources_;
  std::unique_ptr<FrontPath> front_;
  DaemonSettings settings_;
  Sink sink_;
  SessionRecorder recorder_;  ///< offered to by the capture, IMU and panel threads
  Timestamp startedAt_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  std::atomic<bool> captureEnded_{false};
  std::atomic<bool> backEnded_{false};
  std::atomic<int> framesInHand_{0};       ///< frames taken from frames_ or backFrames_ whose loop turn has not ended
  std::atomic<bool> frontDrained_{false};  ///< the front source ended and the estimator read all it gave
  std::atomic<std::uint64_t> shown_{0};
  std::atomic<bool> imuEnded_{false};
  std::atomic<bool> forgetUser_{false};
  std::atomic<std::uint64_t> estimates_{0};
  std::atomic<std::uint64_t> faces_{0};
  drivers::LatestMailbox<drivers::Frame> frames_;
  drivers::LatestMailbox<drivers::Frame> backFrames_;
  Heartbeats beats_;
  std::size_t captureId_ = 0, imuId_ = 0, estimateId_ = 0, backCaptureId_ = 0, renderId_ = 0;
  std::vector<std::thread> threads_;

  // The IMU thread writes, the estimation and render threads read (clang's -Wthread-safety checks every access:
  // tests/thread_safety).
  mutable Mutex orientationMutex_;
  CondVar orientationCv_;
  motion::AhrsState ahrs_ FL_GUARDED_BY(orientationMutex_);
  motion::OrientationHistory history_ FL_GUARDED_BY(orientationMutex_);
  /// The newest IMU sample read (the history holds it only once the AHRS is aligned).
  std::optional<Timestamp> newestImu_ FL_GUARDED_BY(orientationMutex_);
  /// The newest frame stamp the estimator asked about (lossless pacing).
  std::optional<Timestamp> newestFrame_ FL_GUARDED_BY(orientationMutex_);
  std::uint64_t imuSamples_ FL_GUARDED_BY(orientationMutex_) = 0;
  std::uint64_t imuFaults_ FL_GUARDED_BY(orientationMutex_) = 0;
  std::uint64_t ahrsRefused_ FL_GUARDED_BY(orientationMutex_) = 0;
  bool imuFaultLatest_ FL_GUARDED_BY(orientationMutex_) = false;  ///< the IMU's newest read was a fault
  std::string lastImuFault_ FL_GUARDED_BY(orientationMutex_);

  // Published state: the estimation and render threads write, the diagnostics thread reads.
  mutable Mutex stateMutex_;
  std::optional<FrontResult> latest_ FL_GUARDED_BY(stateMutex_);
  std::optional<BackResult> latestBack_ FL_GUARDED_BY(stateMutex_);
  LightHold lights_ FL_GUARDED_BY(stateMutex_);  ///< the front's face lights, for the render thread to pair by stamp
  CondVar lightCv_;  ///< the front published (or drained), or the back asked: a waiting frame of the other re-checks
  /// Lossless replays: the newest back frame stamp the render thread asked a light for, and whether it is done. The
  /// front waits while it is more than losslessBackLead ahead of it, so the LightHold (capacity 10 s of front frames)
  /// still holds the light of every back frame still to come, however much faster the front runs.
  std::optional<Timestamp> backAsked_ FL_GUARDED_BY(stateMutex_);
  std::optional<Timestamp> firstFront_ FL_GUARDED_BY(stateMutex_);
  bool renderDone_ FL_GUARDED_BY(stateMutex_) = false;
  /// The age of the light the newest back frame was drawn under, and how far the device's rotation since turned it
  /// (IMU known), or why it was drawn without one.
  std::optional<double> lastLightAge_ms_ FL_GUARDED_BY(stateMutex_);
  std::optional<double> lastLightTurn_deg_ FL_GUARDED_BY(stateMutex_);
  std::string lastLightWhy_ FL_GUARDED_BY(stateMutex_);
  std::uint64_t backRendered_ FL_GUARDED_BY(stateMutex_) = 0;
  std::uint64_t markers_ FL_GUARDED_BY(stateMutex_) = 0;
  std::uint64_t backUnreadable_ FL_GUARDED_BY(stateMutex_) = 0;
  std::string backOutput_ FL_GUARDED_BY(stateMutex_);
  struct UserProgress {
    UserLearner::Stage stage = UserLearner::Stage::Off;  ///< set from the front path at construction
    int shapeFrames = 0, faceFrames = 0;
    std::string lastError;
  } user_ FL_GUARDED_BY(stateMutex_);  ///< a copy of the front path's learner, for the diagnostics thread
  /// The last kEvents source events and faults, oldest first.
  std::deque<std::string> events_ FL_GUARDED_BY(stateMutex_);
  std::optional<std::string> fatal_ FL_GUARDED_BY(stateMutex_);
  std::uint64_t unreadable_ FL_GUARDED_BY(stateMutex_) = 0;
  std::uint64_t noOrientation_ FL_GUARDED_BY(stateMutex_) = 0;

  // Snapshots: the diagnostics thread asks, the estimation thread draws its next front frame and the render thread
  // reads back its next drawn frame (a cost only when asked).
  std::atomic<bool> snapshotWanted_{false};
  std::atomic<bool> backSnapshotWanted_{false};
  CondVar snapshotCv_;
  std::optional<Snapshot> snapshot_ FL_GUARDED_BY(stateMutex_);
  std::uint64_t snapshotSerial_ FL_GUARDED_BY(stateMutex_) = 0;  ///< front snapshots drawn so far
  std::optional<Snapshot> backSnapshot_ FL_GUARDED_BY(stateMutex_);
  std::uint64_t backSnapshotSerial_ FL_GUARDED_BY(stateMutex_) = 0;
};

}  // namespace facelight::daemon
