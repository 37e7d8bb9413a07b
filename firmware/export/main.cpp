// facelight-export: a recording's frames to PNG files and/or a video file common players open (MJPG in AVI,
// OpenCV's own writer). Raw formats are converted with their recorded stride; MJPEG frames are decoded, and a
// frame that does not decode is counted and skipped.
//
//   facelight-export --in run.flrec --stream front --png-dir frames/ --every 10
//   facelight-export --in run.flrec --stream back --video back.avi
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "facelight/core/checked.hpp"
#include "facelight/drivers/recording/reader.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::recording;

namespace {

/// The frame as an 8-bit BGR image (a copy), or an error naming the frame.
Result<cv::Mat> toBgr(const FrameRecordView& f) {
  const FrameFormat& ff = f.info.format;
  const int w = ff.width, h = ff.height;
  auto* p0 = const_cast<std::uint8_t*>(f.planes[0].data());
  const std::size_t s0 = ff.planes[0].stride;
  cv::Mat out;
  switch (ff.fourcc) {
    case fourcc::kMjpeg:
    case fourcc::kJpeg: {
      cv::Mat buf(1, static_cast<int>(f.planes[0].size()), CV_8UC1, p0);
      out = cv::imdecode(buf, cv::IMREAD_COLOR);
      if (out.empty()) return makeError("MJPEG frame does not decode");
      return out;
    }
    case fourcc::kGrey: cv::cvtColor(cv::Mat(h, w, CV_8UC1, p0, s0), out, cv::COLOR_GRAY2BGR); return out;
    case fourcc::kRgb24: cv::cvtColor(cv::Mat(h, w, CV_8UC3, p0, s0), out, cv::COLOR_RGB2BGR); return out;
    case fourcc::kBgr24: return cv::Mat(h, w, CV_8UC3, p0, s0).clone();
    case fourcc::kYuyv: cv::cvtColor(cv::Mat(h, w, CV_8UC2, p0, s0), out, cv::COLOR_YUV2BGR_YUYV); return out;
    case fourcc::kNv12: cv::cvtColor(cv::Mat(h + h / 2, w, CV_8UC1, p0, s0), out, cv::COLOR_YUV2BGR_NV12); return out;
    case fourcc::kNv12M: {
      // Two planes with their own strides: gather into one tight NV12 image.
      cv::Mat nv12(h + h / 2, w, CV_8UC1);
      cv::Mat(h, w, CV_8UC1, p0, s0).copyTo(nv12.rowRange(0, h));
      cv::Mat(h / 2, w, CV_8UC1, const_cast<std::uint8_t*>(f.planes[1].data()), ff.planes[1].stride)
          .copyTo(nv12.rowRange(h, h + h / 2));
      cv::cvtColor(nv12, out, cv::COLOR_YUV2BGR_NV12);
      return out;
    }
    default: return makeError("pixel format " + fourccToString(ff.fourcc) + " cannot be exported");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-export: recording frames to PNG files and an MJPG/AVI video"};
  std::string in, stream, pngDir, video;
  std::uint32_t every = 1;
  double fps = 0;
  app.add_option("--in,-i", in, "recording")->required()->check(CLI::ExistingFile);
  app.add_option("--stream,-s", stream, "frame stream to export (default: the first)");
  app.add_option("--png-dir", pngDir, "write frame_NNNNNN_seqS.png files here");
  app.add_option("--every", every, "keep every N-th frame")->check(CLI::PositiveNumber);
  app.add_option("--video", video, "write an MJPG AVI video (any player opens it)");
  app.add_option("--fps", fps, "video frame rate (default: from the frame stamps)");
  CLI11_PARSE(app, argc, argv);
  if (pngDir.empty() && video.empty()) {
    std::fprintf(stderr, "facelight-export: nothing to do: give --png-dir and/or --video\n");
    return 2;
  }
  auto r = RecordingReader::open(in);
  if (!r) {
    std::fprintf(stderr, "facelight-export: %s\n", r.error().message.c_str());
    return 4;
  }
  const RecordingReader& rec = **r;
  if (rec.truncation()) std::fprintf(stderr, "facelight-export: note: %s\n", rec.truncation()->c_str());
  if (rec.versionNote()) std::fprintf(stderr, "facelight-export: note: %s\n", rec.versionNote()->c_str());
  for (const auto& p : rec.problems()) std::fprintf(stderr, "facelight-export: note: %s\n", p.message.c_str());
  if (stream.empty()) {
    const auto s = rec.streams();
    if (s.empty()) {
      std::fprintf(stderr, "facelight-export: %s holds no frames\n", in.c_str());
      return 4;
    }
    stream = s.front();
  }
  std::vector<FrameRecordView> frames;
  std::size_t bad = 0;
  for (const RecordRef& ref : rec.records()) {
    if (ref.type != RecordType::Frame) continue;
    auto f = rec.frame(ref);
    if (!f) {
      ++bad;
      std::fprintf(stderr, "facelight-export: skipped: %s\n", f.error().message.c_str());
      continue;
    }
    if (f->info.stream == stream) frames.push_back(std::move(f.value()));
  }
  if (frames.empty()) {
    std::fprintf(stderr, "facelight-export: no frames of stream '%s' in %s\n", stream.c_str(), in.c_str());
    return 4;
  }
  if (fps <= 0) {
    const double span =
        static_cast<double>(checked::diffSat(frames.back().info.stamp, frames.front().info.stamp).count()) * 1e-9;
    fps = frames.size() > 1 && span > 0 ? (static_cast<double>(frames.size()) - 1) / span : 30.0;
    fps /= every;
  }
  if (!pngDir.empty()) std::filesystem::create_directories(pngDir);
  cv::VideoWriter writer;
  std::size_t pngs = 0, videoFrames = 0;
  for (std::size_t i = 0; i < frames.size(); i += every) {
    auto bgr = toBgr(frames[i]);
    if (!bgr) {
      ++bad;
      std::fprintf(stderr, "facelight-export: frame #%u (%zu of stream %s): %s; skipped\n", frames[i].info.sequence, i,
                   stream.c_str(), bgr.error().message.c_str());
      continue;
    }
    if (!pngDir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%06zu_seq%u.png", i, frames[i].info.sequence);
      const std::string path = (std::filesystem::path(pngDir) / name).string();
      if (!cv::imwrite(path, *bgr)) {
        std::fprintf(stderr, "facelight-export: %s: cannot write\n", path.c_str());
        return 4;
      }
      ++pngs;
    }
    if (!video.empty()) {
      if (!writer.isOpened()) {
        writer.open(video, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, bgr->size(), true);
        if (!writer.isOpened()) {
          std::fprintf(stderr, "facelight-export: %s: cannot open an MJPG/AVI writer\n", video.c_str());
          return 4;
        }
      }
      writer.write(*bgr);
      ++videoFrames;
    }
  }
  writer.release();
  std::printf("facelight-export: %s [%s]: %zu frames, %zu PNG, %zu video frames at %.3f fps, %zu skipped\n", in.c_str(),
              stream.c_str(), frames.size(), pngs, videoFrames, fps, bad);
  return 0;
}
