#include "common.hpp"

#include <charconv>
#include <iostream>
#include <sstream>

#include "facelight/datasets/pgm.hpp"

namespace facelight::faceeval {
namespace {

std::optional<double> number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size()) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

Result<Combo> parseCombo(const std::string& name) {
  Combo c;
  c.name = name;
  const auto slash = name.find('/');
  if (slash == std::string::npos) return makeError("faceeval: combination '" + name + "' has no detector/ prefix");
  const std::string det = name.substr(0, slash);
  if (det == "haar") {
    c.dlib = false;
  } else if (det != "dlib") {
    return makeError("faceeval: combination '" + name + "': unknown detector '" + det + "' (haar or dlib)");
  }
  std::stringstream ss(name.substr(slash + 1));
  std::string tok;
  while (std::getline(ss, tok, '+')) {
    std::optional<double> v;
    if (tok == "none") continue;
    if (tok == "histeq") {
      c.pre.equalize = true;
    } else if (tok == "lmraw" && c.dlib) {
      c.landmarksOnRaw = true;
    } else if (tok == "refine" && c.dlib) {
      c.refine = true;
    } else if (tok.rfind("gamma", 0) == 0 && (v = number(tok.substr(5)))) {
      c.pre.gamma = *v;
    } else if (tok.rfind("clahe", 0) == 0 && (v = number(tok.substr(5)))) {
      c.pre.claheClip = *v;
    } else if (tok.rfind("thr", 0) == 0 && c.dlib && (v = number(tok.substr(3)))) {
      c.threshold = *v;
    } else if (tok.rfind('x', 0) == 0 && (v = number(tok.substr(1)))) {
      c.pre.resize = *v;
    } else {
      return makeError("faceeval: combination '" + name + "': unknown token '" + tok + "'");
    }
  }
  if (Status s = c.pre.validate(); !s) return makeError("faceeval: combination '" + name + "': " + s.error().message);
  return c;
}

Result<std::shared_ptr<const face::DlibLandmarkModel>> sharedLandmarkModel() {
  static std::shared_ptr<const face::DlibLandmarkModel> model;  // the tool's one copy (~100 MB)
  if (!model) {
    auto m = face::DlibLandmarkModel::load();
    if (!m) return m.error();
    model = *m;
  }
  return model;
}

Result<std::unique_ptr<face::FaceDetector>> makeDetector(const Combo& combo) {
  if (!combo.dlib) {
    face::HaarOptions o;
    o.preprocess = combo.pre;
    auto d = face::HaarFaceDetector::create(o);
    if (!d) return d.error();
    return std::unique_ptr<face::FaceDetector>(std::move(*d));
  }
  auto model = sharedLandmarkModel();
  if (!model) return model.error();
  face::DlibOptions o;
  o.preprocess = combo.pre;
  o.refineLandmarks = combo.refine;
  o.adjustThreshold = combo.threshold;
  o.landmarksOnPreprocessed = !combo.landmarksOnRaw;
  auto d = face::DlibFaceDetector::create(*model, o);
  if (!d) return d.error();
  return std::unique_ptr<face::FaceDetector>(std::move(*d));
}

Result<Loaded> loadSamples(const StudyOptions& options) {
  auto ds = datasets::scanYaleDataset(options.data);
  if (!ds) return ds.error();
  Loaded out;
  out.dataset = std::move(*ds);
  for (std::size_t si = 0; si < out.dataset.subjects.size(); ++si) {
    const auto& subj = out.dataset.subjects[si];
    for (std::size_t k = 0; k < subj.images.size(); ++k) {
      const auto& img = subj.images[k];
      const bool frontal = img.azimuth_deg == 0 && img.elevation_deg == 0;
      if (!frontal && k % static_cast<std::size_t>(options.every) != 0) continue;
      out.samples.push_back(Sample{si, img, radToDeg(angleBetween(img.lightDirection(), Vec3(0, 0, -1))), frontal});
    }
  }
  std::cerr << "faceeval: " << out.dataset.subjects.size() << " subjects, " << out.samples.size() << " images used ("
            << out.dataset.imageCount() << " usable, " << out.dataset.badCount()
            << " flagged .pgm.bad skipped on purpose)\n";
  if (out.samples.empty()) return makeError("faceeval: no images in " + options.data.string());
  return out;
}

Result<cv::Mat> paddedFrame(const Sample& s, const StudyOptions& options, cv::Point& origin) {
  auto img = datasets::readPgm(s.image.file);
  if (!img) return img.error();
  const cv::Mat crop(img->height, img->width, CV_8U, img->pixels.data());
  auto frame = face::padIntoFrame(crop, options.padWidth, options.padHeight, options.padMode);
  if (!frame) return makeError(s.image.file.string() + ": " + frame.error().message);
  origin = cv::Point((options.padWidth - crop.cols) / 2, (options.padHeight - crop.rows) / 2);
  return *frame;
}

ImageView viewOf(const cv::Mat& gray) {
  return ImageView{gray.data, gray.cols, gray.rows, gray.step[0], PixelFormat::Gray8};
}

}  // namespace facelight::faceeval
