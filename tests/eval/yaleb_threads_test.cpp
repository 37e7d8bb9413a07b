// YaleEvaluation::run on several threads (firmware/eval/yaleb_eval.cpp): the same estimates, failures and order as on
// one, from the same dev data (three subjects, every third image, leave-one-out), and the folds' models built once for
// both runs.
#include <gtest/gtest.h>

#include <filesystem>

#include "facelight/light/shading_estimator.hpp"
#include "yaleb_eval.hpp"

namespace facelight::eval {
namespace {

const std::filesystem::path kDev = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data/yaleb-dev";

TEST(YaleEvaluationThreads, ThreeThreadsGiveOneThreadsResultsInOneThreadsOrder) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "~3.5 min under the sanitizers (the models' photometric stereo unoptimised): the RelWithDebInfo "
                  "run checks it in ~2 s";
#endif
  if (!std::filesystem::exists(kDev)) GTEST_SKIP() << "../shared absent: " << kDev.string();
  auto ds = datasets::scanYaleDataset(kDev);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  ds->subjects.resize(3);
  // Every third image (~22 a subject, lights all round): the photometric stereo and the runs stay short under the
  // sanitizers (all 64 took ~7 min there).
  for (datasets::YaleSubject& subject : ds->subjects) {
    std::vector<datasets::YaleImage> kept;
    for (std::size_t i = 0; i < subject.images.size(); i += 3) kept.push_back(subject.images[i]);
    subject.images = std::move(kept);
  }
  datasets::FaceModelBuildSettings build;
  build.registerLandmarks = false;  // no dlib here: the plain mean of the other two
  auto ev = YaleEvaluation::prepare(*ds, 0, build);
  ASSERT_TRUE(ev.ok()) << ev.error().message;
  const EstimatorConfig config{
      "shading", "default",
      [](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, light::ShadingSettings{}); },
      0.5, nullptr};
  std::size_t calls = 0, last = 0;
  const ConfigResult one = ev->run(config, [&](std::size_t done, std::size_t total) {
    ++calls;
    EXPECT_EQ(done, last + 1);  // one call per image, in order, never two at once
    EXPECT_EQ(total, ds->imageCount());
    last = done;
  });
  EXPECT_EQ(calls, ds->imageCount());
  ev->setThreads(3);
  EXPECT_EQ(ev->threads(), 3);
  calls = 0;
  last = 0;
  const ConfigResult three = ev->run(config, [&](std::size_t done, std::size_t) {
    ++calls;
    EXPECT_EQ(done, last + 1);
    last = done;
  });
  EXPECT_EQ(calls, ds->imageCount());
  ASSERT_EQ(one.images.size(), three.images.size());
  ASSERT_EQ(one.images.size(), ds->imageCount());
  std::size_t estimated = 0;
  for (std::size_t i = 0; i < one.images.size(); ++i) {
    const ImageResult& a = one.images[i];
    const ImageResult& b = three.images[i];
    ASSERT_EQ(a.file, b.file) << i;
    EXPECT_EQ(a.subject, b.subject);
    EXPECT_EQ(a.failed, b.failed) << a.file;
    EXPECT_EQ(a.failure, b.failure) << a.file;
    if (a.failed) continue;
    ++estimated;
    EXPECT_EQ(a.estimate, b.estimate) << a.file;  // bit for bit: the same model, the same estimator, the same image
    EXPECT_EQ(a.error_deg, b.error_deg) << a.file;
  }
  EXPECT_GT(estimated, ds->imageCount() * 9 / 10);
  ev->setThreads(0);
  EXPECT_EQ(ev->threads(), 1);  // at least one
}

}  // namespace
}  // namespace facelight::eval
