// facelight-facemodel: builds the generic face model (normals, albedo, depth, mask) by photometric stereo from a
// dataset laid out like ../shared/data/yaleb-dev, and writes it in the FLFM format (docs/face-model.md).
//
//   facelight-facemodel --data ../shared/data/yaleb-dev -o assets/face_model.flfm [--scale 0.5]
//                       [--subjects yaleB01,yaleB02] [--exclude yaleB03] [--preview DIR] [--no-register]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/landmark_template.hpp"
#include "facelight/datasets/progress.hpp"

using namespace facelight;

namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// Pictures a person would rather look at than read: normals as RGB, albedo, depth (shaded), mask.
void writePreviews(const light::FaceModel& m, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  cv::Mat normals(m.height, m.width, CV_8UC3, cv::Scalar(0, 0, 0)), albedo(m.height, m.width, CV_8U, cv::Scalar(0)),
      depth(m.height, m.width, CV_8U, cv::Scalar(0)), mask(m.height, m.width, CV_8U, cv::Scalar(0));
  float dmin = 1e9f, dmax = -1e9f;
  for (std::size_t i = 0; i < m.valid.size(); ++i)
    if (m.valid[i]) dmin = std::min(dmin, m.depth[i]), dmax = std::max(dmax, m.depth[i]);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const auto i = m.index(x, y);
      if (!m.valid[i]) continue;
      const Vec3f& n = m.normal[i];
      normals.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(127.5f * (1 - n.z())), cv::saturate_cast<uchar>(127.5f * (1 - n.y())),
                    cv::saturate_cast<uchar>(127.5f * (1 + n.x())));
      albedo.at<uchar>(y, x) = cv::saturate_cast<uchar>(128.f * m.albedo[i]);
      depth.at<uchar>(y, x) = cv::saturate_cast<uchar>(255.f * (dmax - m.depth[i]) / std::max(1e-6f, dmax - dmin));
      mask.at<uchar>(y, x) = 255;
    }
  cv::Mat row, big;
  std::vector<cv::Mat> tiles = {normals, cv::Mat(), cv::Mat(), cv::Mat()};
  cv::cvtColor(albedo, tiles[1], cv::COLOR_GRAY2BGR);
  cv::cvtColor(depth, tiles[2], cv::COLOR_GRAY2BGR);
  cv::cvtColor(mask, tiles[3], cv::COLOR_GRAY2BGR);
  cv::hconcat(tiles, row);
  cv::resize(row, big, {}, 2.0 / std::max(0.25, m.scale), 2.0 / std::max(0.25, m.scale), cv::INTER_NEAREST);
  cv::imwrite((dir / "face_model.png").string(), big);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Build the generic face model by photometric stereo over a Yale-B-style dataset"};
  std::string data, out, subjects, exclude, preview;
  datasets::FaceModelBuildSettings settings;
  app.add_option("--data", data, "dataset folder (yaleBNN/ subfolders)")->required();
  app.add_option("-o,--output", out, "output model file (FLFM)")->required();
  app.add_option("--scale", settings.scale, "model pixels per crop pixel")->check(CLI::Range(0.1, 1.0));
  app.add_option("--subjects", subjects, "comma-separated subjects to use (default: all)");
  app.add_option("--exclude", exclude, "comma-separated subjects to leave out");
  app.add_option("--preview", preview, "folder for PNG previews of the model");
  bool noRegister = false;
  app.add_flag("--no-register", noRegister, "average the subjects unregistered (no landmark warp)");
  app.add_option("--align-rotation", settings.alignRotation,
                 "turn each registered subject's normals onto the mean's: 0 off, 1 pitch only, 2 any rotation")
      ->check(CLI::Range(0, 2))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  settings.registerLandmarks = !noRegister;

  auto ds = datasets::scanYaleDataset(data);
  if (!ds) {
    std::fprintf(stderr, "facelight-facemodel: %s\n", ds.error().message.c_str());
    return 1;
  }
  std::vector<std::string> use = splitList(subjects);
  const auto excluded = splitList(exclude);
  if (use.empty())
    for (const auto& s : ds->subjects) use.push_back(s.name);
  std::erase_if(use,
                [&](const std::string& s) { return std::find(excluded.begin(), excluded.end(), s) != excluded.end(); });
  // dlib's 68 points on each subject's frontal-lit crop register the subjects onto their mean before averaging (a
  // sharper mean face) and become the model's landmark template.
  datasets::ProgressBar bar("photometric stereo", use.size());
  auto model = datasets::buildRegisteredFaceModel(
      *ds, use, settings, [&](std::size_t d, std::size_t) { bar.update(d); },
      [](const std::string& line) { std::fprintf(stderr, "facelight-facemodel: %s\n", line.c_str()); });
  bar.finish();
  if (!model) {
    std::fprintf(stderr, "facelight-facemodel: %s\n", model.error().message.c_str());
    return 1;
  }
  const auto bytes = light::serializeFaceModel(*model);
  std::ofstream f(out, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) {
    std::fprintf(stderr, "facelight-facemodel: cannot write %s\n", out.c_str());
    return 1;
  }
  std::printf("wrote %s: %dx%d model pixels (scale %.2f), %zu valid, %zu bytes\n%s\n", out.c_str(), model->width,
              model->height, model->scale, model->validCount(), bytes.size(), model->provenance.c_str());
  if (!preview.empty()) writePreviews(*model, preview);
  return 0;
}
