// Hardware-in-the-loop: recordings drive the daemon's real threads (capture, IMU + AHRS, estimation) through the
// same FrameSource / ImuSource interfaces as the unit's camera and chip.
//  * frames without a face: every frame is read and answered "no face", the IMU aligns, the run ends cleanly;
//  * a real face (Yale B, from ../shared): the light in the front camera and, through the AHRS orientation and
//    devkit's mount, in the world (ENU) — against the flash's known direction carried through the same rotations;
//  * the diagnostics protocol on the live daemon; start refused without sources.
// The shipped face model contains yaleb-dev's subjects, so the face case checks the wiring, not the accuracy
// (facelight-eval measures that, leave-subjects-out).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "facelight/daemon/daemon.hpp"
#include "facelight/drivers/recording/imu_replay_source.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/replay.hpp"
#include "facelight/face/image_convert.hpp"
#include "replay_fixture.hpp"

using namespace facelight;
using namespace facelight::daemon;
namespace fs = std::filesystem;

namespace {

const fs::path kShared = FACELIGHT_SHARED_DIR;
const fs::path kFaceModel = fs::path(FACELIGHT_SOURCE_DIR) / "assets" / "face_model.flfm";

std::shared_ptr<const face::DlibLandmarkModel> landmarks() {
  static std::shared_ptr<const face::DlibLandmarkModel> m = [] {
    auto r = face::DlibLandmarkModel::load();
    return r ? *r : nullptr;
  }();
  return m;
}

// A recording's streams as the daemon's sources: the front stream, and its IMU and back stream when asked for.
DaemonSources replaySources(const fs::path& file, bool imu, bool back) {
  DaemonSources src;
  auto reader = drivers::recording::RecordingReader::open(file.string());
  EXPECT_TRUE(reader.ok()) << reader.error().message;
  if (!reader) return src;
  drivers::recording::ReplayOptions ro;
  for (const char* stream : {"front", "back"}) {
    if (std::string(stream) == "back" && !back) break;
    ro.stream = stream;
    auto s = drivers::recording::ReplayFrameSource::create(*reader, ro);
    EXPECT_TRUE(s.ok()) << s.error().message;
    if (s) (ro.stream == "front" ? src.front : src.back) = std::move(*s);
  }
  if (imu) src.imu = std::make_unique<drivers::recording::ImuReplaySource>(*reader);
  return src;
}

struct ReplayRun {
  std::vector<FrontResult> results;
  std::string status;
  std::string light;
  std::string unknown;
  std::string recorded;  ///< the `record stop` answer, with `recordInto`
};

// Replays `file` through a Daemon (as fast as possible) until it finishes; collects every result. With
// `recordInto`, the daemon records the session there from before its first frame (`record start`, `record stop`).
ReplayRun replay(const fs::path& file, FrontPathSettings fs_ = {}, std::size_t orientationCapacity = 4096,
                 const fs::path& recordInto = {}) {
  ReplayRun run;
  auto model = loadFaceModelFile(kFaceModel.string());
  EXPECT_TRUE(model.ok()) << model.error().message;
  fs_.inputGamma = 1.0;
  fs_.T_device_front.linear() = hil::R_device_front_devkit();
  auto path = FrontPath::create(landmarks(), std::move(*model), fs_);
  EXPECT_TRUE(path.ok()) << path.error().message;
  DaemonSources src = replaySources(file, true, false);
  DaemonSettings ds;
  ds.losslessFrames = true;
  ds.orientationCapacity = orientationCapacity;
  ds.recorder.dir = recordInto.parent_path();
  ds.recorder.keepFreeBytes = std::uint64_t{1} << 20;  // whatever /tmp holds on the test machine
  std::mutex m;
  Daemon d(std::move(src), std::move(*path), ds, [&](const FrontResult& r) {
    std::lock_guard lock(m);
    run.results.push_back(r);
  });
  if (!recordInto.empty()) {
    const auto started = nlohmann::json::parse(
        d.handleRequest("record start  " + recordInto.filename().string() + " "));  // spaces trimmed
    EXPECT_EQ(started.value("file", ""), recordInto.string()) << started.dump();
    EXPECT_TRUE(d.panelState(drivers::monotonicNow()).recording);  // the LED says so
  }
  const Status st = d.start();
  EXPECT_TRUE(st.ok()) << st.error().message;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  while (!d.finished() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(d.finished()) << "the replay did not finish within 240 s";
  run.status = d.handleRequest("status");
  run.light = d.handleRequest("light");
  run.unknown = d.handleRequest("shutdown");
  if (!recordInto.empty()) {
    run.recorded = d.handleRequest("record stop");
    EXPECT_FALSE(d.panelState(drivers::monotonicNow()).recording);
  }
  d.requestStop();
  d.join();
  return run;
}

fs::path tempFile(const std::string& tag) {
  return fs::temp_directory_path() / ("facelight-hil-" + tag + "-" + std::to_string(::getpid()) + ".flrec");
}

// The front path with the shipped face model and default settings (the tests that need a daemon, not its readings).
Result<std::unique_ptr<FrontPath>> shippedFacePath() {
  auto model = loadFaceModelFile(kFaceModel.string());
  if (!model) return model.error();
  return FrontPath::create(landmarks(), std::move(*model), {});
}

// A recording of `frames` flat gray frames (no face) and its IMU, at tempFile(tag).
fs::path grayReplay(const std::string& tag, int frames) {
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(120, 160, CV_8UC1, cv::Scalar(90));
  spec.frames = frames;
  const fs::path file = tempFile(tag);
  EXPECT_TRUE(hil::writeReplay(file, spec).ok());
  return file;
}

// One subject's flash images within `maxOffAxis_deg` of the camera, in file order, each centred in a 640x480 frame,
// with the flash's direction in the camera.
struct Flash {
  cv::Mat frame;
  Vec3 light;
};
std::vector<Flash> flashesOf(const fs::path& dir, double maxOffAxis_deg) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const std::regex name(R"(A([+-]\d{3})E([+-]\d{2})\.pgm$)");
  std::vector<Flash> out;
  for (const fs::path& f : files) {
    std::smatch m;
    const std::string s = f.filename().string();
    if (!std::regex_search(s, m, name)) continue;
    const Vec3 l = cameraFromAzimuthElevation(degToRad(std::stod(m[1])), degToRad(std::stod(m[2])));
    if (radToDeg(angleBetween(l, Vec3(0, 0, -1))) > maxOffAxis_deg) continue;
    const cv::Mat crop = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    auto frame = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
    if (crop.empty() || !frame) continue;
    out.push_back({*frame, l});
  }
  return out;
}

}  // namespace

TEST(DaemonReplay, FramesWithoutAFaceAreEachAnsweredNoFace) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(480, 640, CV_8UC1, cv::Scalar(90));
  spec.frames = 8;
  const fs::path file = tempFile("noface");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  const ReplayRun run = replay(file);
  fs::remove(file);
  // Lossless replay: every frame reaches the estimator (live, the newest frame wins and a replaced one is counted).
  ASSERT_EQ(run.results.size(), 8u);
  for (std::size_t i = 0; i < run.results.size(); ++i) {
    const FrontResult& r = run.results[i];
    EXPECT_FALSE(r.faceFound);
    EXPECT_FALSE(r.front.valid);
    EXPECT_EQ(r.front.failure, "no face in the frame");
    EXPECT_EQ(r.stamp, spec.firstFrame + Duration(std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / 30)) *
                                                  static_cast<std::int64_t>(i)));
  }
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["estimates"], 8);
  EXPECT_EQ(j["faces"], 0);
  EXPECT_TRUE(j["imu"]["aligned"]);
  EXPECT_GT(j["imu"]["samples"].get<int>(), 100);
  EXPECT_EQ(j["front"]["stats"]["frames"], 8);
  EXPECT_EQ(j["estimate"]["failure"], "no face in the frame");
  EXPECT_EQ(nlohmann::json::parse(run.light)["sequence"], 7);
  EXPECT_NE(
      nlohmann::json::parse(run.unknown)["error"].get<std::string>().find("requests: status, light, ping, snapshot"),
      std::string::npos);
}

TEST(DaemonReplay, ASnapshotDrawsTheNextFrontFrameIntoAPng) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(480, 640, CV_8UC1, cv::Scalar(90));
  cv::rectangle(spec.gray, cv::Rect(20, 300, 100, 100), cv::Scalar(200), cv::FILLED);  // the PNG must show it
  spec.frames = 40;
  const fs::path file = tempFile("snapshot");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  const fs::path dir = fs::temp_directory_path() / ("facelight-snapshot-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto model = loadFaceModelFile(kFaceModel.string());
  ASSERT_TRUE(model.ok()) << model.error().message;
  FrontPathSettings fs_;
  fs_.inputGamma = 1.0;
  auto path = FrontPath::create(landmarks(), std::move(*model), fs_);
  ASSERT_TRUE(path.ok()) << path.error().message;
  DaemonSettings ds;
  ds.losslessFrames = true;
  ds.snapshotDir = dir;
  ds.snapshotWait = std::chrono::seconds(30);  // the first frame, even under the sanitizers on a busy machine
  Daemon d(replaySources(file, true, false), std::move(*path), ds);
  ASSERT_TRUE(d.start().ok());
  // Asked as the replay starts: the estimation thread draws the next frame it reads (40 frames: plenty to come).
  const auto reply = nlohmann::json::parse(d.handleRequest("snapshot"));
  ASSERT_TRUE(reply.contains("front")) << reply.dump();
  EXPECT_FALSE(reply.contains("back"));  // no back path
  const auto& j = reply["front"];
  EXPECT_EQ(j["file"], (dir / "front.png").string());
  EXPECT_EQ(j["caption"], "no face");
  EXPECT_EQ(j["width"], 640);
  EXPECT_LT(j["sequence"].get<int>(), 40);
  const cv::Mat png = cv::imread((dir / "front.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.size(), cv::Size(640, 480));
  ASSERT_EQ(png.type(), CV_8UC3);
  EXPECT_EQ(png.at<cv::Vec3b>(350, 70), cv::Vec3b(200, 200, 200));  // the frame's own picture
  EXPECT_EQ(png.at<cv::Vec3b>(100, 300), cv::Vec3b(90, 90, 90));
  EXPECT_FALSE(fs::exists(dir / "front.part.png"));
  d.requestStop();
  EXPECT_NE(nlohmann::json::parse(d.handleRequest("snapshot"))["error"].get<std::string>().find("stopping"),
            std::string::npos);
  d.join();
  fs::remove(file);
  fs::remove_all(dir);
}

TEST(DaemonReplay, SnapshotsAreRefusedWithoutAFolder) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  auto path = shippedFacePath();
  ASSERT_TRUE(path.ok()) << path.error().message;
  const fs::path file = grayReplay("nosnapshot", 2);
  Daemon d(replaySources(file, false, false), std::move(*path), DaemonSettings{});
  EXPECT_NE(nlohmann::json::parse(d.handleRequest("snapshot"))["error"].get<std::string>().find("--snapshot-dir"),
            std::string::npos);
  fs::remove(file);
}

TEST(DaemonReplay, ARecordingNameThatIsNotUtf8IsRefusedAndStatusStaysJson) {
  // Issue 26, break 2: `record start \xff\xfe` went into the event list unescaped, and every JSON dump after it
  // threw ("internal error"), the panel's status dump without a catch. Refused now, in an answer that is JSON, and
  // `status` answers JSON after it.
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  auto path = shippedFacePath();
  ASSERT_TRUE(path.ok()) << path.error().message;
  const fs::path file = grayReplay("badname", 2);
  const fs::path dir = fs::temp_directory_path() / ("facelight-hil-badname-" + std::to_string(::getpid()));
  DaemonSettings ds;
  ds.recorder.dir = dir;
  ds.recorder.keepFreeBytes = std::uint64_t{1} << 20;  // whatever /tmp holds on the test machine
  Daemon d(replaySources(file, false, false), std::move(*path), ds);
  const std::string answer = d.handleRequest("record start \xff\xfe");
  nlohmann::json started;
  ASSERT_NO_THROW(started = nlohmann::json::parse(answer)) << answer;
  ASSERT_TRUE(started.contains("error")) << answer;
  EXPECT_NE(started["error"].get<std::string>().find("UTF-8"), std::string::npos) << answer;
  nlohmann::json status;
  const std::string text = d.handleRequest("status");
  ASSERT_NO_THROW(status = nlohmann::json::parse(text)) << text;
  EXPECT_TRUE(status.contains("workers")) << text;
  EXPECT_FALSE(status.contains("recording")) << text;
  EXPECT_FALSE(fs::exists(dir) && !fs::is_empty(dir)) << "no file was made";
  fs::remove_all(dir);
  fs::remove(file);
}

TEST(DaemonReplay, AFastReplayKeepsItsImuWithinReachOfTheFrames) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  // 30 s of IMU after the last frame and a history of 2.5 s: unpaced, the IMU thread would be at the end of the
  // recording before the first frame is read, the frames' stamps long gone from the history; lossless, it waits.
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(120, 160, CV_8UC1, cv::Scalar(90));
  spec.frames = 6;
  spec.imuTail = std::chrono::seconds(30);
  const fs::path file = tempFile("lead");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  const ReplayRun run = replay(file, {}, 512);
  fs::remove(file);
  ASSERT_EQ(run.results.size(), 6u);
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["frames_without_orientation"], 0) << run.status;
  // Held within a second of the frames: the 0.5 s before them, their 0.2 s and at most the 1 s lead, at 200 Hz.
  EXPECT_LT(j["imu"]["samples"].get<int>(), 400);
}

TEST(DaemonReplay, AFaceGivesTheLightInTheCameraAndInTheWorld) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path pgm = kShared / "data/yaleb-dev/yaleB05/yaleB05_P00A+020E+10.pgm";
  if (!fs::exists(pgm)) GTEST_SKIP() << "../shared absent: " << pgm;
  const cv::Mat crop = cv::imread(pgm.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(crop.empty());
  auto frame = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
  ASSERT_TRUE(frame.ok());
  hil::ReplaySpec spec;
  spec.gray = *frame;
  spec.frames = 4;
  const fs::path file = tempFile("face");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  FrontPathSettings fs_;
  fs_.tracker.detectEvery = 2;  // a detection and a tracked frame, twice
  const ReplayRun run = replay(file, fs_);
  fs::remove(file);
  ASSERT_EQ(run.results.size(), 4u);
  const Vec3 truthCamera = cameraFromAzimuthElevation(degToRad(20), degToRad(10));
  const Vec3 truthWorld = spec.R_world_device * hil::R_device_front_devkit() * truthCamera;
  for (const FrontResult& r : run.results) {
    ASSERT_TRUE(r.faceFound) << r.front.failure;
    ASSERT_TRUE(r.front.valid) << r.front.failure;
    ASSERT_FALSE(r.front.lights.empty());
    const double errCamera = radToDeg(angleBetween(r.front.lights.front().direction, truthCamera));
    EXPECT_LT(errCamera, 12.0) << "sequence " << r.sequence;
    std::printf("sequence %u (%s): %.2f deg from the flash\n", r.sequence, r.detected ? "detected" : "tracked",
                errCamera);
    ASSERT_TRUE(r.world.has_value()) << r.note;
    const Vec3 world = r.world->estimate.lights.front().direction;
    // The same error in the world: the AHRS orientation from a still device is exact to its filter's rounding.
    EXPECT_NEAR(radToDeg(angleBetween(world, truthWorld)), errCamera, 0.5) << "sequence " << r.sequence;
    // The flash is beside the camera, in front of the user, who faces north: it shines from the north, from above.
    EXPECT_GT(world.y(), 0.8);
    EXPECT_GT(world.z(), 0);
  }
  EXPECT_TRUE(run.results[0].detected);
  EXPECT_FALSE(run.results[1].detected);
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["faces"], 4);
  ASSERT_TRUE(j["estimate"]["lights"].is_array());
  EXPECT_TRUE(j["estimate"]["lights"][0].contains("azimuth_deg"));
}

TEST(DaemonReplay, TheUserIsLearntFromFramesWhoseLightNobodyKnows) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path dir = kShared / "data/yaleb-dev/yaleB05";
  if (!fs::exists(dir)) GTEST_SKIP() << "../shared absent: " << dir;
  // One user under 48 lights (the subject's flashes within 75° of the camera, in file order), one per frame.
  hil::ReplaySpec spec;
  std::vector<Vec3> truth;
  for (const Flash& f : flashesOf(dir, 75)) {
    spec.sequence.push_back(f.frame);
    truth.push_back(f.light);
  }
  ASSERT_GE(spec.sequence.size(), 40u);
  spec.frames = static_cast<int>(spec.sequence.size());
  const fs::path file = tempFile("user");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  FrontPathSettings fs_;
  fs_.user.shapeFrames = 10;
  fs_.user.faceFrames = 20;
  const ReplayRun run = replay(file, fs_);
  fs::remove(file);
  ASSERT_EQ(run.results.size(), spec.sequence.size());
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["user"]["stage"], "learnt") << run.status;
  // The frames are read before and after (a face the tracker loses under harsh side light is missed, and counted).
  std::vector<double> err;
  for (std::size_t i = 0; i < run.results.size(); ++i) {
    const FrontResult& r = run.results[i];
    if (r.front.valid) err.push_back(radToDeg(angleBetween(r.front.lights.front().direction, truth[i])));
  }
  ASSERT_GE(err.size(), run.results.size() * 8 / 10);
  std::sort(err.begin(), err.end());
  std::printf("%zu of %zu frames read: median %.2f deg, max %.2f deg\n", err.size(), run.results.size(),
              err[err.size() / 2], err.back());
  EXPECT_LT(err[err.size() / 2], 10.0);
}

TEST(DaemonReplay, ASessionRecordedByTheDaemonReplaysAsTheSameSession) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path faces = kShared / "data/yaleb-dev/yaleB05";
  if (!fs::exists(faces)) GTEST_SKIP() << "../shared absent: " << faces;
  hil::ReplaySpec spec;
  for (const Flash& f : flashesOf(faces, 45)) spec.sequence.push_back(f.frame);
  ASSERT_GE(spec.sequence.size(), 10u);
  spec.frames = static_cast<int>(spec.sequence.size());
  const fs::path source = tempFile("session-source");
  ASSERT_TRUE(hil::writeReplay(source, spec).ok());
  const fs::path dir = fs::temp_directory_path() / ("facelight-hil-record-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path recorded = dir / "field.flrec";

  const ReplayRun first = replay(source, {}, 4096, recorded);
  ASSERT_EQ(first.results.size(), spec.sequence.size());
  const auto answer = nlohmann::json::parse(first.recorded);
  EXPECT_EQ(answer["state"], "stopped") << first.recorded;
  EXPECT_EQ(answer["frames"]["front"], spec.sequence.size()) << first.recorded;
  EXPECT_TRUE(answer["dropped"].empty()) << first.recorded;  // a fast replay waits for the estimator, not the disk
  const auto status = nlohmann::json::parse(first.status);
  EXPECT_EQ(status["recording"]["file"], recorded.string()) << first.status;

  // The recording against its source, record by record: the frames byte for byte, the IMU samples as read.
  auto src = drivers::recording::RecordingReader::open(source.string());
  auto rec = drivers::recording::RecordingReader::open(recorded.string());
  ASSERT_TRUE(src.ok() && rec.ok());
  const auto meta = nlohmann::json::parse((*rec)->metadata().value_or("{}"));
  EXPECT_EQ(meta["recorded_by"], "facelightd");
  const auto srcFrames = (*src)->recordsOfType(drivers::recording::RecordType::Frame);
  const auto recFrames = (*rec)->recordsOfType(drivers::recording::RecordType::Frame);
  ASSERT_EQ(recFrames.size(), srcFrames.size());
  for (std::size_t i = 0; i < srcFrames.size(); ++i) {
    auto a = (*src)->frame((*src)->records()[srcFrames[i]]);
    auto b = (*rec)->frame((*rec)->records()[recFrames[i]]);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(b->info.sequence, a->info.sequence);
    EXPECT_EQ(b->info.stamp, a->info.stamp);
    EXPECT_EQ(b->info.format, a->info.format);
    ASSERT_EQ(b->planes.size(), a->planes.size());
    EXPECT_TRUE(std::equal(b->planes[0].begin(), b->planes[0].end(), a->planes[0].begin(), a->planes[0].end()))
        << "frame " << i;
  }
  const auto srcImu = (*src)->recordsOfType(drivers::recording::RecordType::Imu);
  const auto recImu = (*rec)->recordsOfType(drivers::recording::RecordType::Imu);
  ASSERT_GT(recImu.size(), 0u);
  ASSERT_LE(recImu.size(), srcImu.size());
  EXPECT_EQ(answer["imu_samples"], recImu.size());
  for (std::size_t i = 0; i < recImu.size(); ++i) {
    auto a = (*src)->imu((*src)->records()[srcImu[i]]);
    auto b = (*rec)->imu((*rec)->records()[recImu[i]]);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(b->stamp, a->stamp) << "IMU sample " << i;
    ASSERT_EQ(b->gyro_radps, a->gyro_radps) << "IMU sample " << i;
  }
  // The IMU covers every frame (the estimator waited for it to pass each frame's stamp).
  auto lastImu = (*rec)->imu((*rec)->records()[recImu.back()]);
  auto lastFrame = (*rec)->frame((*rec)->records()[recFrames.back()]);
  EXPECT_GE(lastImu->stamp, lastFrame->info.stamp);

  // Replayed as hardware, the field session gives the same session: every light, bit for bit.
  const ReplayRun second = replay(recorded);
  ASSERT_EQ(second.results.size(), first.results.size());
  std::size_t lit = 0;
  for (std::size_t i = 0; i < first.results.size(); ++i) {
    const FrontResult& a = first.results[i];
    const FrontResult& b = second.results[i];
    EXPECT_EQ(b.sequence, a.sequence);
    ASSERT_EQ(b.front.valid, a.front.valid) << "frame " << i;
    if (!a.front.valid) continue;
    ++lit;
    EXPECT_EQ(b.front.lights.front().direction, a.front.lights.front().direction) << "frame " << i;
    ASSERT_EQ(b.world.has_value(), a.world.has_value());
    if (a.world) {
      EXPECT_EQ(b.world->estimate.lights.front().direction, a.world->estimate.lights.front().direction);
    }
  }
  EXPECT_GE(lit, first.results.size() / 2);
  fs::remove(source);
  fs::remove_all(dir);
}

namespace {

// A camera that streams nothing and then fails for good (the device's driver gave up).
class FailingCamera final : public drivers::FrameSource {
 public:
  Status start() override { return {}; }
  void stop() override { stopped = true; }
  drivers::NextFrame next(std::chrono::milliseconds timeout) override {
    std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(10)));
    if (++calls < 5) return {drivers::NextStatus::Timeout, {}, {}};
    return {drivers::NextStatus::Failed, {}, "VIDIOC_DQBUF: Input/output error"};
  }
  Status setControls(const drivers::ControlSettings&) override { return {}; }
  const drivers::FrameFormat& format() const override { return format_; }
  std::string name() const override { return "fake camera"; }
  drivers::FrameSourceStats stats() const override { return {}; }
  std::vector<drivers::SourceEvent> takeEvents() override { return {}; }
  int calls = 0;
  std::atomic<bool> stopped{false};

 private:
  drivers::FrameFormat format_;
};

// An IMU that NACKs on every read.
class NackingImu final : public drivers::ImuSource {
 public:
  drivers::ImuRead next(Duration) override {
    ++calls;
    return {drivers::ImuReadStatus::Fault, {}, makeError("i2c 0x68: NACK")};
  }
  std::string describe() const override { return "fake ICM-20948"; }
  std::atomic<int> calls{0};
};

}  // namespace

TEST(DaemonReplay, AFailedCameraIsFatalAndANackingImuIsReported) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  auto path = shippedFacePath();
  ASSERT_TRUE(path.ok()) << path.error().message;
  DaemonSources src;
  auto cam = std::make_unique<FailingCamera>();
  auto imu = std::make_unique<NackingImu>();
  FailingCamera* camera = cam.get();
  NackingImu* chip = imu.get();
  src.front = std::move(cam);
  src.imu = std::move(imu);
  Daemon d(std::move(src), std::move(*path), {});
  ASSERT_TRUE(d.start().ok());
  EXPECT_FALSE(d.start().ok());  // once
  for (int i = 0; i < 200 && !d.fatal(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(d.fatal().has_value());
  EXPECT_NE(d.fatal()->find("VIDIOC_DQBUF: Input/output error"), std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(350));
  const auto j = nlohmann::json::parse(d.statusJson());
  EXPECT_EQ(j["imu"]["last_fault"], "i2c 0x68: NACK");
  EXPECT_GE(j["imu"]["faults"].get<int>(), 2);
  // Backed off one poll period per fault (100 ms), not spinning on the bus.
  EXPECT_LE(chip->calls.load(), 10);
  EXPECT_FALSE(j["healthy"]);  // the capture worker failed: no more watchdog pings
  d.requestStop();
  d.join();
  EXPECT_TRUE(camera->stopped);
}

TEST(DaemonReplay, StartNeedsItsSources) {
  Daemon d({}, nullptr, {});
  const Status s = d.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("no front camera source"), std::string::npos);
}

// The sun calibration inside the front path: frames of one subject, each under the device orientation that puts a
// fixed sun on its flash, with a site and clock: the pairs are kept, every estimate is the uncorrected one turned by
// the learnt pitch in the head frame (checked against a path that does not calibrate), and forgetting the user
// forgets the calibration.
TEST(DaemonFrontPath, TheUsersPitchIsCalibratedFromTheSunAndForgottenWithTheUser) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  const fs::path dir = kShared / "data/yaleb-dev/yaleB07";
  if (!fs::exists(dir)) GTEST_SKIP() << "../shared absent: " << dir;
  auto make = [](bool calibrate) {
    auto model = loadFaceModelFile(kFaceModel.string());
    EXPECT_TRUE(model.ok());
    FrontPathSettings s;
    s.inputGamma = 1.0;
    s.calibrateWithSun = calibrate;
    s.user.enabled = false;  // the two paths must read every frame through the same face
    auto p = FrontPath::create(landmarks(), std::move(*model), s);
    EXPECT_TRUE(p.ok());
    return std::move(*p);
  };
  auto sunPath = make(true), plainPath = make(false);
  geo::SpaInput site;
  site.utc = geo::CivilTime{2026, 6, 21, 18, 0, 0};
  site.latitude_deg = 48.0;
  site.longitude_deg = 11.0;  // the sun high in the south-west
  const auto sun = geo::solarPosition(site, geo::SolarAlgorithm::Fast);
  ASSERT_TRUE(sun.ok());
  std::uint32_t seq = 0;
  std::size_t kept = 0, compared = 0;
  for (const Flash& f : flashesOf(dir, 60)) {
    const Vec3& l = f.light;
    const cv::Mat* frame = &f.frame;
    const ImageView v{frame->data, frame->cols, frame->rows, frame->step[0], PixelFormat::Gray8};
    // Device = front camera (identity mount), turned from facing north until it sees the sun where the flash was.
    geo::DeviceOrientation o;
    o.R_world_device = Quat::FromTwoVectors(hil::R_world_device_facingNorth() * l, sun->directionEnu) *
                       Quat(hil::R_world_device_facingNorth());
    const Timestamp t{std::chrono::milliseconds(33 * seq)};
    const FrontResult a = sunPath->process(v, t, seq, o, site), b = plainPath->process(v, t, seq, o, site);
    ++seq;
    if (a.sunPair == "kept") ++kept;
    if (!a.front.valid || !b.front.valid || !a.face) continue;
    const Mat3 rch = a.face->R_cam_head.normalized().toRotationMatrix();
    const Mat3 turn =
        rch * Eigen::AngleAxisd(degToRad(a.sunPitch_deg), Vec3::UnitX()).toRotationMatrix() * rch.transpose();
    EXPECT_LT(angleBetween(a.front.lights.front().direction, turn * b.front.lights.front().direction), 1e-6);
    ASSERT_TRUE(a.world.has_value());
    ++compared;
  }
  std::printf("%zu frames compared, %zu pairs kept, pitch %.2f deg\n", compared, kept,
              radToDeg(sunPath->sunCalibration().pitch()));
  EXPECT_GE(compared, 20u);
  EXPECT_GE(kept, 10u);
  EXPECT_EQ(sunPath->sunCalibration().count(), kept);
  EXPECT_GT(std::abs(sunPath->sunCalibration().pitch()), 0.0);
  EXPECT_LT(std::abs(radToDeg(sunPath->sunCalibration().pitch())), 20.0);
  sunPath->resetUser();
  EXPECT_EQ(sunPath->sunCalibration().count(), 0u);
  EXPECT_EQ(sunPath->sunCalibration().pitch(), 0.0);
}

namespace {

// A back stage without GL: counts what the render thread gives it, on which thread it lives.
struct StageLog {
  std::mutex m;
  std::thread::id made, destroyed;
  int frames = 0, withLight = 0;
  std::vector<bool> lit;                  ///< per frame, in the order drawn: was it given a face light
  std::vector<Vec3> strongest;            ///< and its strongest light (front camera frame), where it had one
  std::vector<Timestamp> strongestStamp;  ///< the back frame's stamp
  /// Per frame drawn with a light: the ephemeris elevation it was given (the fusion found the light to be the sun).
  std::vector<std::optional<double>> sunElevation;
};

class FakeStage final : public BackStage {
 public:
  explicit FakeStage(std::shared_ptr<StageLog> log) : log_(std::move(log)) {
    std::lock_guard lock(log_->m);
    log_->made = std::this_thread::get_id();
  }
  ~FakeStage() override {
    std::lock_guard lock(log_->m);
    log_->destroyed = std::this_thread::get_id();
  }
  BackResult process(const BackFrame& frame, const LightEstimate* front, std::optional<double> sunElevation) override {
    const Timestamp stamp = frame.stamp;
    std::lock_guard lock(log_->m);
    ++log_->frames;
    if (front) ++log_->withLight;
    log_->lit.push_back(front != nullptr);
    if (front && !front->lights.empty()) {
      log_->strongest.push_back(front->lights.front().direction);
      log_->strongestStamp.push_back(stamp);
      log_->sunElevation.push_back(sunElevation);
    }
    BackResult r;
    r.stamp = stamp;
    r.sequence = frame.sequence;
    r.presented = frame.view.width == 64;  // the recording's back frames are 64 wide
    if (capture_) {  // "drawn": the frame itself, inverted (so a test can tell it from the camera's picture)
      capture_ = false;
      cv::Mat scratch;
      if (auto g = face::grayView(frame.view, scratch)) cv::cvtColor(255 - *g, r.drawn, cv::COLOR_GRAY2BGR);
    }
    return r;
  }
  std::string outputName() const override { return "fake"; }
  void captureNext() override { capture_ = true; }

 private:
  std::shared_ptr<StageLog> log_;
  bool capture_ = false;
};

struct BackRun {
  Status started;
  std::string status;
  std::uint64_t shown = 0;
  bool ready = false;
  std::optional<std::string> fatal;
  std::string snapshot;  ///< the answer to a snapshot request made as the replay starts, if asked for
};

BackRun runWithBack(const fs::path& file, std::function<Result<std::unique_ptr<BackStage>>()> factory,
                    bool withBackSource = true, DaemonSettings ds = {}, FrontPathSettings fps = {},
                    bool withImu = false, bool askSnapshot = false) {
  BackRun out;
  auto model = loadFaceModelFile(kFaceModel.string());
  auto path = FrontPath::create(landmarks(), std::move(*model), fps);
  DaemonSources src = replaySources(file, withImu, withBackSource);
  src.makeBackStage = std::move(factory);
  ds.losslessFrames = true;
  Daemon d(std::move(src), std::move(*path), ds);
  out.started = d.start();
  if (!out.started) return out;
  if (askSnapshot) out.snapshot = d.handleRequest("snapshot");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!d.finished() && !d.fatal() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  out.status = d.statusJson();
  out.shown = d.framesShown();
  out.ready = d.ready();
  out.fatal = d.fatal();
  d.requestStop();
  d.join();
  return out;
}

std::function<Result<std::unique_ptr<BackStage>>()> fakeStage(std::shared_ptr<StageLog> log) {
  return [log]() -> Result<std::unique_ptr<BackStage>> {
    return std::unique_ptr<BackStage>(std::make_unique<FakeStage>(log));
  };
}

/// Six frames with a real face (Yale B, padded to 640x480), then eight without (the user looked away), a back frame
/// 1 ms after each front one. An error (to skip with) when dlib's model or ../shared is absent.
Result<hil::ReplaySpec> faceThenAway() {
  if (!landmarks()) return makeError("dlib's landmark model is absent (libdlib-data)");
  const fs::path pgm = kShared / "data/yaleb-dev/yaleB05/yaleB05_P00A+020E+10.pgm";
  if (!fs::exists(pgm)) return makeError("../shared absent: " + pgm.string());
  const cv::Mat crop = cv::imread(pgm.string(), cv::IMREAD_GRAYSCALE);
  if (crop.empty()) return makeError("unreadable: " + pgm.string());
  auto face = face::padIntoFrame(crop, 640, 480, face::PadMode::MidGray);
  if (!face) return face.error();
  hil::ReplaySpec spec;
  for (int i = 0; i < 14; ++i) spec.sequence.push_back(i < 6 ? *face : cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)));
  spec.back = cv::Mat(48, 64, CV_8UC1, cv::Scalar(120));
  spec.frames = 14;
  return spec;
}

}  // namespace

TEST(DaemonReplay, TheBackStreamIsDrawnOnItsOwnThreadAndReadyWaitsForTheFirstFrameShown) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(240, 320, CV_8UC1, cv::Scalar(90));  // no face: the stage gets no light
  spec.back = cv::Mat(48, 64, CV_8UC1, cv::Scalar(120));
  spec.frames = 8;
  const fs::path file = tempFile("back");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  auto log = std::make_shared<StageLog>();
  const BackRun run = runWithBack(file, [log]() -> Result<std::unique_ptr<BackStage>> {
    return std::unique_ptr<BackStage>(std::make_unique<FakeStage>(log));
  });
  ASSERT_TRUE(run.started.ok()) << run.started.error().message;
  EXPECT_FALSE(run.fatal.has_value()) << *run.fatal;
  EXPECT_EQ(run.shown, 8u);
  EXPECT_TRUE(run.ready);
  EXPECT_EQ(log->frames, 8);
  EXPECT_EQ(log->withLight, 0);  // no face was ever found
  EXPECT_NE(log->made, std::this_thread::get_id());
  EXPECT_EQ(log->made, log->destroyed) << "the stage (its EGL context) must die on the thread that made it";
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["back"]["output"], "fake");
  EXPECT_EQ(j["back"]["shown"], 8);
  EXPECT_EQ(j["back"]["rendered"], 8);
  EXPECT_EQ(j["back"]["light_missing"], "no face light yet");

  // A stage that cannot be made (no display): fatal, and said why.
  const BackRun broken =
      runWithBack(file, []() -> Result<std::unique_ptr<BackStage>> { return makeError("display: no DRM device"); });
  ASSERT_TRUE(broken.started.ok());
  ASSERT_TRUE(broken.fatal.has_value());
  EXPECT_NE(broken.fatal->find("back path: display: no DRM device"), std::string::npos) << *broken.fatal;
  EXPECT_FALSE(broken.ready);
  // A back stage without a back camera is refused before anything starts.
  const BackRun half = runWithBack(
      file, []() -> Result<std::unique_ptr<BackStage>> { return makeError("unused"); }, false);
  ASSERT_FALSE(half.started.ok());
  EXPECT_NE(half.started.error().message.find("back camera needs its back stage"), std::string::npos);
  fs::remove(file);
}

TEST(DaemonReplay, ASnapshotAlsoWritesTheBackFrameAsDrawn) {
  if (!landmarks()) GTEST_SKIP() << "dlib's landmark model is absent (libdlib-data)";
  hil::ReplaySpec spec;
  spec.gray = cv::Mat(240, 320, CV_8UC1, cv::Scalar(90));
  spec.back = cv::Mat(48, 64, CV_8UC1, cv::Scalar(120));
  spec.frames = 40;
  const fs::path file = tempFile("backsnapshot");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  const fs::path dir = fs::temp_directory_path() / ("facelight-backsnapshot-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  DaemonSettings ds;
  ds.snapshotDir = dir;
  ds.snapshotWait = std::chrono::seconds(30);
  auto log = std::make_shared<StageLog>();
  const BackRun run = runWithBack(
      file,
      [log]() -> Result<std::unique_ptr<BackStage>> {
        return std::unique_ptr<BackStage>(std::make_unique<FakeStage>(log));
      },
      true, ds, {}, false, true);
  ASSERT_TRUE(run.started.ok()) << run.started.error().message;
  const auto j = nlohmann::json::parse(run.snapshot);
  ASSERT_TRUE(j.contains("front") && j.contains("back")) << run.snapshot;
  EXPECT_EQ(j["front"]["file"], (dir / "front.png").string()) << run.snapshot;
  EXPECT_EQ(j["back"]["file"], (dir / "back.png").string()) << run.snapshot;
  EXPECT_EQ(j["back"]["caption"], "no marker");
  // The stage's drawn frame (the fake draws the camera's picture inverted), not the camera's picture.
  const cv::Mat png = cv::imread((dir / "back.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.size(), cv::Size(64, 48));
  EXPECT_EQ(png.at<cv::Vec3b>(10, 10), cv::Vec3b(135, 135, 135));
  // The status keeps the back result, not its picture: the snapshot's frame is not held by it.
  EXPECT_EQ(nlohmann::json::parse(run.status)["back"]["shown"], 40);
  fs::remove(file);
  fs::remove_all(dir);
}

TEST(DaemonReplay, WhenTheFaceLightIsTheSunTheStageGetsTheEphemerisElevation) {
  auto spec = faceThenAway();  // 6 frames of yaleB05 lit by the flash at A+20 E+10, then no face
  if (!spec) GTEST_SKIP() << spec.error().message;
  // A site and a clock: 48° N 11° E, the first frame at 2026-06-21 18:00:00 UTC (the sun in the west, ~20° up).
  const double firstUnix_s = 1782064800.0;
  DaemonSettings ds;
  ds.site = Site{48.0, 11.0, 0.0};
  ds.clock = WallClock(spec->firstFrame, firstUnix_s);
  geo::SpaInput at;
  at.utc = ds.clock->utcAt(spec->firstFrame);
  at.latitude_deg = 48.0;
  at.longitude_deg = 11.0;
  const auto sun = geo::solarPosition(at, geo::SolarAlgorithm::Fast);
  ASSERT_TRUE(sun.ok());
  // The device turned from facing north until its front camera (devkit's mount) sees the sun where the flash was.
  const Vec3 flash = cameraFromAzimuthElevation(degToRad(20), degToRad(10));
  const Mat3 R0 = spec->R_world_device;
  spec->R_world_device =
      Quat::FromTwoVectors(R0 * hil::R_device_front_devkit() * flash, sun->directionEnu).toRotationMatrix() * R0;
  const fs::path file = tempFile("ephemeris");
  ASSERT_TRUE(hil::writeReplay(file, *spec).ok());
  FrontPathSettings fps;
  fps.inputGamma = 1.0;
  fps.T_device_front.linear() = hil::R_device_front_devkit();
  fps.user.enabled = false;
  auto log = std::make_shared<StageLog>();
  const BackRun run = runWithBack(
      file,
      [log]() -> Result<std::unique_ptr<BackStage>> {
        return std::unique_ptr<BackStage>(std::make_unique<FakeStage>(log));
      },
      true, ds, fps, true);
  fs::remove(file);
  ASSERT_TRUE(run.started.ok()) << run.started.error().message;
  EXPECT_FALSE(run.fatal.has_value()) << *run.fatal;
  // The face's light is found to be the sun (the device is still, the estimate within its error of the ephemeris —
  // 4–7° here, which the estimator's spread, its model's error, admits and its fit's own σ of < 1° would not),
  // so each back frame drawn under it gets the ephemeris's elevation — the 6 with the face and the 8 after it, held
  // (the hold keeps the elevation with the light; the tracker ends its track on the blank frames instead of reading
  // the mean shape there until the next detection, which gave them a light that was not the sun).
  std::lock_guard lock(log->m);
  ASSERT_FALSE(log->sunElevation.empty());
  int given = 0;
  for (const std::optional<double>& e : log->sunElevation) {
    if (!e) continue;
    ++given;
    EXPECT_NEAR(radToDeg(*e), radToDeg(elevationFromEnu(sun->directionEnu)), 0.02);  // the sun moves 0.004° in 0.5 s
  }
  std::printf("%d of %zu lit back frames drawn at the ephemeris elevation %.3f deg\n", given, log->sunElevation.size(),
              radToDeg(elevationFromEnu(sun->directionEnu)));
  EXPECT_EQ(log->sunElevation.size(), 14u);
  EXPECT_EQ(given, 14);
}

TEST(DaemonReplay, EachBackFrameIsLitByTheFaceLightOfItsTimeHeldBrieflyWhileTheFaceIsMissed) {
  auto made = faceThenAway();
  if (!made) GTEST_SKIP() << made.error().message;
  const hil::ReplaySpec& spec = *made;
  const fs::path file = tempFile("hold");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  DaemonSettings ds;
  ds.lightHold.hold = std::chrono::milliseconds(100);  // three front frames at 30 fps
  FrontPathSettings fps;
  fps.tracker.detectEvery = 1;  // a detection on every frame: the blank frames have no face
  auto log = std::make_shared<StageLog>();
  const BackRun run = runWithBack(file, fakeStage(log), true, ds, fps);
  fs::remove(file);
  ASSERT_TRUE(run.started.ok()) << run.started.error().message;
  ASSERT_FALSE(run.fatal.has_value()) << *run.fatal;
  // Back frame i (stamp = front i + 1 ms) pairs with the newest face frame at or before it: front i while the face
  // is there, then front 5 while it is no more than 100 ms old (i ≤ 7: 67 ms + 1 ms; i = 8: 101 ms), then none.
  // The lossless replay waits for the front to pass each back frame's stamp, so this holds however the threads ran.
  std::vector<bool> expected(14, false);
  for (int i = 0; i <= 7; ++i) expected[i] = true;
  EXPECT_EQ(log->lit, expected);
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_EQ(j["faces"], 6);
  EXPECT_EQ(j["back"]["light_missing"], "no face light for longer than the hold");
}

TEST(DaemonReplay, AHeldLightTurnsWithTheDeviceBetweenItsFaceFrameAndTheBackFrame) {
  // The user looks away after six frames while the device turns about the vertical at 60°/s: the light the back
  // frames are drawn under (held from front frame 5) must turn in the camera as a light fixed in the world does.
  auto made = faceThenAway();
  if (!made) GTEST_SKIP() << made.error().message;
  hil::ReplaySpec spec = *made;
  spec.spinWorld_radps = Vec3(0, 0, degToRad(60));
  const fs::path file = tempFile("turn");
  ASSERT_TRUE(hil::writeReplay(file, spec).ok());
  FrontPathSettings fps;
  fps.tracker.detectEvery = 1;
  fps.T_device_front.linear() = hil::R_device_front_devkit();
  auto log = std::make_shared<StageLog>();
  const BackRun run = runWithBack(file, fakeStage(log), true, {}, fps, true);
  fs::remove(file);
  ASSERT_TRUE(run.started.ok()) << run.started.error().message;
  ASSERT_FALSE(run.fatal.has_value()) << *run.fatal;
  ASSERT_EQ(log->lit, std::vector<bool>(14, true));  // held all along (2 s)
  ASSERT_EQ(log->strongest.size(), 14u);
  // Back frame i ≥ 5 is lit by front frame 5's light: d_i = M(t5 → t_i)·d_5 in the camera, with M from the truth.
  const Mat3 rdc = hil::R_device_front_devkit();
  const Vec3 d5 = log->strongest[5];
  const Mat3 R5 = hil::replayOrientation(spec, log->strongestStamp[5]);
  for (std::size_t i = 6; i < 14; ++i) {
    const Mat3 Ri = hil::replayOrientation(spec, log->strongestStamp[i]);
    const Vec3 expected = rdc.transpose() * Ri.transpose() * R5 * rdc * d5;
    const double off = radToDeg(angleBetween(log->strongest[i], expected));
    EXPECT_LT(off, 0.5) << "back frame " << i;
    std::printf("back frame %zu: the held light turned %.2f deg, %.3f deg off the truth\n", i,
                radToDeg(angleBetween(log->strongest[i], d5)), off);
  }
  // And the turn is real: 8 frames at 60°/s, some 16° of rotation about the vertical.
  EXPECT_GT(radToDeg(angleBetween(log->strongest[13], d5)), 8.0);
  const auto j = nlohmann::json::parse(run.status);
  EXPECT_NEAR(j["back"]["light_turn_deg"].get<double>(), 60.0 * j["back"]["light_age_ms"].get<double>() / 1000, 0.5);
}
