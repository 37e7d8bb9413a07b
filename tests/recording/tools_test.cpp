// The recorder and exporter as a user runs them: synthetic frames through the fake device and the real capture
// code into a file, that file through the fake device again (bit-exact), a re-cut, a disk that fills (a 1 MiB
// tmpfs when this machine lets us mount one), and the export to PNG (pixel-exact for GREY) and MJPG/AVI.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "facelight/drivers/recording/reader.hpp"

using namespace facelight::drivers;
using namespace facelight::drivers::recording;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("fl-tools-" + std::to_string(::getpid()));
  TempDir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

int run(const std::string& cmd) {
  const int r = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
}

std::string bytesOf(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

const std::string kRecord = FACELIGHT_RECORD_TOOL;
const std::string kExport = FACELIGHT_EXPORT_TOOL;

}  // namespace

TEST(Tools, RecordThroughTheFakeDeviceIsBitExactAndReCuts) {
  TempDir t;
  const auto a = t.path / "a.flrec", b = t.path / "b.flrec", c = t.path / "c.flrec", meta = t.path / "m.json";
  std::ofstream(meta) << R"({"board":"ci","intrinsics":{"fx":600,"fy":600,"cx":160,"cy":120}})";
  ASSERT_EQ(
      run(kRecord + " --out " + a.string() + " --synthetic 30 --format YUYV --size 64x48 --metadata " + meta.string()),
      0);
  ASSERT_EQ(run(kRecord + " --out " + a.string() + " --synthetic 3 --format YUYV --size 64x48"), 3)
      << "must refuse to overwrite";
  ASSERT_EQ(run(kRecord + " --out " + b.string() + " --fake-from " + a.string() + " --dmabuf"), 0);
  EXPECT_EQ(bytesOf(a), bytesOf(b));  // record -> fake V4L2 device -> capture -> record: the same bytes
  ASSERT_EQ(run(kRecord + " --out " + c.string() + " --replay " + b.string() + " --from 0.3 --to 0.6"), 0);
  auto r = RecordingReader::open(c.string(), {.strict = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  // 30 fps from the first frame: frames 10..18 lie in [0.3, 0.6] s (frame 9 is at 0.29999997 s).
  EXPECT_EQ((*r)->recordsOfType(RecordType::Frame).size(), 9u);
  ASSERT_TRUE((*r)->metadata().has_value());
  EXPECT_NE((*r)->metadata()->find("\"fx\":600"), std::string::npos);
  EXPECT_EQ(run(kRecord + " --out " + (t.path / "x.flrec").string() + " --synthetic 3 --metadata /nonexistent"), 2);
}

TEST(Tools, ADiskThatFillsIsARefusalAndTheFileStaysReadable) {
  TempDir t;
  const fs::path mnt = t.path / "tiny";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "); the injected-ENOSPC unit test covers it";
  const auto out = mnt / "full.flrec";
  const int code = run(kRecord + " --out " + out.string() + " --synthetic 40 --format YUYV --size 320x240");
  std::size_t records = 0;
  bool readable = false, truncated = true;
  {
    auto r = RecordingReader::open(out.string(), {.strict = true});  // unmapped before the umount
    readable = r.ok();
    if (readable) {
      records = (*r)->records().size();
      truncated = (*r)->truncation().has_value();
    }
  }
  ASSERT_EQ(::umount(mnt.c_str()), 0) << std::strerror(errno);
  EXPECT_EQ(code, 3);
  ASSERT_TRUE(readable);
  EXPECT_FALSE(truncated);
  EXPECT_GT(records, 3u);
  EXPECT_LT(records, 40u);
}

TEST(Tools, ExportWritesExactGreyPngsAndAPlayableVideo) {
  TempDir t;
  const auto a = t.path / "g.flrec";
  ASSERT_EQ(run(kRecord + " --out " + a.string() + " --synthetic 12 --format GREY --size 40x30"), 0);
  const auto pngs = t.path / "png";
  const auto avi = t.path / "v.avi";
  ASSERT_EQ(run(kExport + " --in " + a.string() + " --png-dir " + pngs.string() + " --every 4 --video " + avi.string()),
            0);
  auto r = RecordingReader::open(a.string());
  ASSERT_TRUE(r.ok());
  const auto frames = (*r)->recordsOfType(RecordType::Frame);
  for (std::size_t i : {0u, 4u, 8u}) {
    auto f = (*r)->frame((*r)->records()[frames[i]]);
    ASSERT_TRUE(f.ok());
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06zu_seq%u.png", i, f->info.sequence);
    cv::Mat png = cv::imread((pngs / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    ASSERT_EQ(png.cols, 40);
    ASSERT_EQ(png.rows, 30);
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        const std::uint8_t want = f->planes[0][static_cast<std::size_t>(y) * f->info.format.planes[0].stride + x];
        const cv::Vec3b got = png.at<cv::Vec3b>(y, x);
        ASSERT_EQ(got[0], want);
        ASSERT_EQ(got[1], want);
        ASSERT_EQ(got[2], want);
      }
  }
  EXPECT_FALSE(fs::exists(pngs / "frame_000001_seq1.png"));
  cv::VideoCapture cap(avi.string(), cv::CAP_OPENCV_MJPEG);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat f0;
  ASSERT_TRUE(cap.read(f0));
  EXPECT_EQ(f0.cols, 40);
  EXPECT_EQ(f0.rows, 30);
}
