#pragma once
// A recording made for the daemon's hardware-in-the-loop tests: gray frames of a given picture at 30 fps and IMU
// samples at 200 Hz of a device held still at a known orientation (gravity and a mid-latitude field, both through
// that orientation) or turning steadily from the first frame on, starting 0.5 s before the first frame. Written with
// the project's own RecordingWriter.
#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "facelight/core/conventions.hpp"
#include "facelight/core/motion_truth.hpp"
#include "facelight/core/result.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/recording/writer.hpp"

namespace facelight::hil {

/// The device upright, screen towards the user, the user facing north: back camera (−z_device) north, y_device up,
/// x_device east.
inline Mat3 R_world_device_facingNorth() {
  Mat3 r;
  r.col(0) = Vec3(1, 0, 0);   // x_device → east
  r.col(1) = Vec3(0, 0, 1);   // y_device → up
  r.col(2) = Vec3(0, -1, 0);  // z_device → south (towards the user, who faces north)
  return r;
}

/// devkit.toml's front mount: camera x = −x_device, y = −y_device, z = +z_device (it looks at the user).
inline Mat3 R_device_front_devkit() { return Vec3(-1, -1, 1).asDiagonal(); }

struct ReplaySpec {
  cv::Mat gray;                   ///< CV_8UC1, the picture every frame shows
  std::vector<cv::Mat> sequence;  ///< if not empty: frame i shows sequence[i % size] instead
  cv::Mat back;                   ///< if not empty (CV_8UC1): a "back" stream, one frame 1 ms after each front one
  int frames = 12;
  double fps = 30;
  double imuRate_Hz = 200;
  Mat3 R_world_device = R_world_device_facingNorth();  ///< the device's orientation (until the first frame)
  /// From the first frame on, the device turns at this rate about a fixed world axis (rad/s, ENU): the orientation
  /// at t is Exp(ω·(t − firstFrame))·R_world_device, the gyro reads the body rate R(t)ᵀω.
  Vec3 spinWorld_radps = Vec3::Zero();
  Timestamp firstFrame{std::chrono::seconds(100)};
  Duration imuLead = std::chrono::milliseconds(500);  ///< the IMU starts this long before the first frame
  Duration imuTail = std::chrono::milliseconds(200);  ///< and ends this long after the last
};

/// The replay's device orientation at t (ReplaySpec::spinWorld_radps).
inline Mat3 replayOrientation(const ReplaySpec& spec, Timestamp t) {
  const double s = std::max(0.0, std::chrono::duration<double>(t - spec.firstFrame).count());
  const double angle = spec.spinWorld_radps.norm() * s;
  if (angle == 0) return spec.R_world_device;
  return Eigen::AngleAxisd(angle, spec.spinWorld_radps.normalized()).toRotationMatrix() * spec.R_world_device;
}

inline Status writeReplay(const std::filesystem::path& file, const ReplaySpec& spec) {
  auto sink = drivers::recording::openFileSink(file.string(), true);
  if (!sink) return sink.error();
  auto w = drivers::recording::RecordingWriter::create(std::move(*sink));
  if (!w) return w.error();
  const Duration imuStep{static_cast<std::int64_t>(1e9 / spec.imuRate_Hz)};
  const Duration frameStep{static_cast<std::int64_t>(1e9 / spec.fps)};
  const Timestamp imuStart = spec.firstFrame + Duration(-spec.imuLead);
  const Timestamp end = spec.firstFrame + frameStep * spec.frames + spec.imuTail;
  const Vec3 fieldWorld(0.0, 22.0, -40.0);  // µT: north and down (a mid-northern-latitude field)
  Timestamp nextFrame = spec.firstFrame;
  int frame = 0;
  for (Timestamp t = imuStart; t < end; t = t + imuStep) {
    while (frame < spec.frames && nextFrame <= t) {
      drivers::FrameInfo info;
      info.stream = "front";
      const cv::Mat& gray =
          spec.sequence.empty() ? spec.gray : spec.sequence[static_cast<std::size_t>(frame) % spec.sequence.size()];
      info.format = drivers::recording::rawFormat(drivers::fourcc::kGrey, gray.cols, gray.rows);
      info.stamp = nextFrame;
      info.sequence = static_cast<std::uint32_t>(frame);
      drivers::FramePlane p;
      p.data = gray.data;
      p.stride = static_cast<std::uint32_t>(gray.step[0]);
      p.bytesUsed = gray.step[0] * static_cast<std::size_t>(gray.rows);
      const std::array<drivers::FramePlane, 1> planes{p};
      if (Status s = (*w)->writeFrame(info, planes); !s) return s;
      if (!spec.back.empty()) {
        drivers::FrameInfo b = info;
        b.stream = "back";
        b.format = drivers::recording::rawFormat(drivers::fourcc::kGrey, spec.back.cols, spec.back.rows);
        b.stamp = nextFrame + Duration(std::chrono::milliseconds(1));
        drivers::FramePlane bp;
        bp.data = spec.back.data;
        bp.stride = static_cast<std::uint32_t>(spec.back.step[0]);
        bp.bytesUsed = spec.back.step[0] * static_cast<std::size_t>(spec.back.rows);
        const std::array<drivers::FramePlane, 1> bplanes{bp};
        if (Status s = (*w)->writeFrame(b, bplanes); !s) return s;
      }
      ++frame;
      nextFrame = spec.firstFrame + frameStep * frame;
    }
    ImuSample s;
    s.stamp = t;
    const Mat3 R_device_world = replayOrientation(spec, t).transpose();
    s.accel_mps2 = R_device_world * Vec3(0, 0, kStandardGravity_mps2);
    s.gyro_radps = t >= spec.firstFrame ? Vec3(R_device_world * spec.spinWorld_radps) : Vec3::Zero();
    s.mag_uT = R_device_world * fieldWorld;
    s.hasAccel = s.hasGyro = s.hasMag = true;
    if (Status st = (*w)->writeImu(s); !st) return st;
  }
  return (*w)->sync();
}

}  // namespace facelight::hil
