// facelight-tageval: detection rate, pose error and time per frame of the tag tracker against decimation and image
// size, on synthetic views with known pose (random distance 0.5-4 m, viewing angle 0-70 deg, roll, image offset,
// sensor noise, some motion blur). Writes tageval.csv, tageval.md and tageval.png to --out.
//
//   facelight-tageval --out docs/tageval --frames 80
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facelight/tracking/synthetic.hpp"
#include "facelight/tracking/tag_detector.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace fs = std::filesystem;
using namespace facelight;
using namespace facelight::tracking;

namespace {

struct Frame {
  cv::Mat image;
  Iso3 truth;
  double distance_m;
};

struct Row {
  int width, height;
  float decimate;
  bool refine;
  int frames, detected;
  double medianPosErr_pct, p90PosErr_pct, medianRotErr_deg, p90RotErr_deg, msPerFrame, cpuMsPerFrame;
};

// CPU time of the process (all detector threads): robust to other jobs sharing the cores, unlike wall time.
double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

std::vector<Frame> makeFrames(const CameraIntrinsics& cam, int n, std::uint64_t seed, double tag_m) {
  const TagFamilyInfo fam = std::move(tagFamilyInfo("tag36h11")).value();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Frame> out;
  for (int i = 0; i < n; ++i) {
    const double d = 0.5 + 3.5 * u(rng);
    const double angle = degToRad(70 * u(rng));
    const double roll = degToRad(360 * u(rng));
    const Vec2 off((u(rng) - 0.5) * 0.5 * cam.width, (u(rng) - 0.5) * 0.5 * cam.height);
    const Iso3 t = lookAtTarget(d, angle, roll, off, &cam);
    RenderSettings rs;
    rs.supersample = 2;
    rs.background = 90 + 80 * u(rng);
    cv::Mat img = renderScene(cam, {std::move(tagTarget(fam, i % 30, tag_m, t)).value()}, rs);
    if (i % 4 == 3) img = motionBlur(img, 3.0, 2 * kPi * u(rng));
    img = addNoise(img, 3.0, seed + static_cast<std::uint64_t>(i));
    out.push_back({img, t, d});
  }
  return out;
}

Row evaluate(AprilTagDetector& det, const std::vector<Frame>& frames, const CameraIntrinsics& cam, double tag_m) {
  Row r{};
  r.width = cam.width;
  r.height = cam.height;
  r.decimate = det.settings().decimate;
  r.refine = det.settings().refineEdges;
  r.frames = static_cast<int>(frames.size());
  std::vector<double> pos, rot;
  double seconds = 0, cpu = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double c0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    Result<TagDetections> d = det.detect(viewOf(frames[i].image), Timestamp{});
    const auto t1 = std::chrono::steady_clock::now();
    cpu += processCpuSeconds() - c0;
    seconds += std::chrono::duration<double>(t1 - t0).count();
    if (!d) continue;
    TagDetections mine = *d;
    const int id = static_cast<int>(i % 30);
    Result<PoseEstimate> e = solveLayoutPose(mine, singleTagLayout(id, tag_m), cam, {});
    if (!e) continue;
    ++r.detected;
    pos.push_back(100.0 * (e->T_cam_layout.translation() - frames[i].truth.translation()).norm() /
                  frames[i].distance_m);
    rot.push_back(radToDeg(rotationDistance(e->T_cam_layout, frames[i].truth)));
  }
  r.medianPosErr_pct = percentile(pos, 0.5);
  r.p90PosErr_pct = percentile(pos, 0.9);
  r.medianRotErr_deg = percentile(rot, 0.5);
  r.p90RotErr_deg = percentile(rot, 0.9);
  r.msPerFrame = 1000.0 * seconds / static_cast<double>(frames.size());
  r.cpuMsPerFrame = 1000.0 * cpu / static_cast<double>(frames.size());
  return r;
}

void plot(const std::vector<Row>& rows, const std::vector<float>& decimations, const fs::path& path) {
  // Three panels against decimation: detection rate, median position error, time per frame; one line per size.
  const int pw = 360, ph = 300, m = 50;
  cv::Mat img(ph + 2 * m, 3 * (pw + m) + m, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[] = {{200, 60, 20}, {20, 120, 220}};
  const char* titles[] = {"detection rate (%)", "median position error (% of range)", "CPU time per frame (ms)"};
  auto value = [](const Row& r, int panel) {
    return panel == 0 ? 100.0 * r.detected / r.frames : panel == 1 ? r.medianPosErr_pct : r.cpuMsPerFrame;
  };
  for (int p = 0; p < 3; ++p) {
    double vmax = 0;
    for (const Row& r : rows)
      if (r.refine && std::isfinite(value(r, p))) vmax = std::max(vmax, value(r, p));
    vmax = p == 0 ? 100.0 : vmax * 1.1 + 1e-9;
    const int x0 = m + p * (pw + m), y0 = m;
    cv::rectangle(img, cv::Rect(x0, y0, pw, ph), cv::Scalar(0, 0, 0));
    cv::putText(img, titles[p], cv::Point(x0, y0 - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", vmax);
    cv::putText(img, buf, cv::Point(x0 + 3, y0 + 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(80, 80, 80));
    const float dmax = decimations.back(), dmin = decimations.front();
    for (float d : decimations) {
      const int x = x0 + static_cast<int>((d - dmin) / (dmax - dmin) * (pw - 20)) + 10;
      std::snprintf(buf, sizeof buf, "%.1f", d);
      cv::putText(img, buf, cv::Point(x - 8, y0 + ph + 16), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
    }
    cv::putText(img, "decimate", cv::Point(x0 + pw / 2 - 30, y0 + ph + 34), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0));
    int s = 0;
    for (int w : {640, 1280}) {
      std::vector<cv::Point> pts;
      for (const Row& r : rows) {
        if (r.width != w || !r.refine || !std::isfinite(value(r, p))) continue;
        const int x = x0 + static_cast<int>((r.decimate - dmin) / (dmax - dmin) * (pw - 20)) + 10;
        const int y = y0 + ph - static_cast<int>(value(r, p) / vmax * ph);
        pts.emplace_back(x, y);
      }
      cv::polylines(img, pts, false, colours[s], 2, cv::LINE_AA);
      for (const cv::Point& q : pts) cv::circle(img, q, 3, colours[s], cv::FILLED, cv::LINE_AA);
      cv::putText(img, w == 640 ? "640x480" : "1280x720", cv::Point(x0 + pw - 90, y0 + 20 + 16 * s),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, colours[s]);
      ++s;
    }
  }
  cv::imwrite(path.string(), img);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-tageval: tag detection rate and pose error against decimation and image size"};
  std::string outDir = "tageval";
  int frames = 80;
  double tag_m = 0.16;
  int threads = 1;
  app.add_option("--out", outDir, "output folder")->capture_default_str();
  app.add_option("--frames", frames, "synthetic frames per image size")->capture_default_str();
  app.add_option("--tag-size", tag_m, "tag edge, metres")->capture_default_str();
  app.add_option("--threads", threads, "detector threads")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (frames < 1) return std::fprintf(stderr, "facelight-tageval: --frames must be >= 1\n"), 2;
  fs::create_directories(outDir);

  TagDetectorSettings base;
  base.threads = threads;
  Result<AprilTagDetector> det = AprilTagDetector::create(base);
  if (!det) return std::fprintf(stderr, "facelight-tageval: %s\n", det.error().message.c_str()), 1;
  const std::vector<float> decimations{1.0f, 1.5f, 2.0f, 3.0f, 4.0f};
  std::vector<Row> rows;
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{1280, 720}}) {
    const CameraIntrinsics cam = pinholeFromFov(w, h, degToRad(62));
    const std::vector<Frame> fr = makeFrames(cam, frames, 1234, tag_m);
    for (bool refine : {true, false}) {
      for (float d : decimations) {
        TagDetectorSettings s = base;
        s.decimate = d;
        s.refineEdges = refine;
        if (Status st = det->retune(s); !st) return std::fprintf(stderr, "%s\n", st.error().message.c_str()), 1;
        rows.push_back(evaluate(*det, fr, cam, tag_m));
        const Row& r = rows.back();
        std::printf(
            "%4dx%-4d decimate %.1f refine %d: detected %3d/%d  pos err median %.2f%% p90 %.2f%%  rot median "
            "%.2f p90 %.2f deg  %.2f ms/frame wall, %.2f ms CPU\n",
            r.width, r.height, r.decimate, r.refine ? 1 : 0, r.detected, r.frames, r.medianPosErr_pct, r.p90PosErr_pct,
            r.medianRotErr_deg, r.p90RotErr_deg, r.msPerFrame, r.cpuMsPerFrame);
      }
    }
  }
  std::ofstream csv(fs::path(outDir) / "tageval.csv");
  csv << "width,height,decimate,refine_edges,frames,detected,detection_rate,median_pos_err_pct,p90_pos_err_pct,"
         "median_rot_err_deg,p90_rot_err_deg,ms_per_frame,cpu_ms_per_frame\n";
  std::ofstream md(fs::path(outDir) / "tageval.md");
  md << "# AprilTag tracker: error against run time\n\n"
     << "Synthetic tag36h11 views with known pose (" << frames << " per size; tag " << tag_m
     << " m; distance 0.5-4 m, viewing angle 0-70 deg, random roll and offset, noise sigma 3, every 4th frame "
        "3 px motion blur; 62 deg horizontal FOV). Pose errors are over detected frames; position error in % of "
        "range. Time is detection only (wall clock and process CPU time; the CPU column is the one to compare on a "
        "shared machine), "
     << threads << " thread(s). Regenerate: `facelight-tageval --out DIR --frames " << frames << "`.\n\n"
     << "| size | decimate | refine edges | detected | median pos err (%) | p90 pos err (%) | median rot err (deg) | "
        "p90 rot err (deg) | ms/frame (wall) | ms/frame (CPU) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    char line[512];
    std::snprintf(line, sizeof line, "%d,%d,%.1f,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", r.width, r.height,
                  r.decimate, r.refine ? 1 : 0, r.frames, r.detected, static_cast<double>(r.detected) / r.frames,
                  r.medianPosErr_pct, r.p90PosErr_pct, r.medianRotErr_deg, r.p90RotErr_deg, r.msPerFrame,
                  r.cpuMsPerFrame);
    csv << line;
    std::snprintf(line, sizeof line, "| %dx%d | %.1f | %s | %d/%d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n",
                  r.width, r.height, r.decimate, r.refine ? "yes" : "no", r.detected, r.frames, r.medianPosErr_pct,
                  r.p90PosErr_pct, r.medianRotErr_deg, r.p90RotErr_deg, r.msPerFrame, r.cpuMsPerFrame);
    md << line;
  }
  plot(rows, decimations, fs::path(outDir) / "tageval.png");
  std::printf("wrote %s/tageval.csv, tageval.md, tageval.png\n", outDir.c_str());
  return 0;
}
