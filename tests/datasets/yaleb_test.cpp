#include "facelight/datasets/yaleb.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "facelight/datasets/pgm.hpp"

namespace facelight::datasets {
namespace {

const std::filesystem::path kDev = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data" / "yaleb-dev";

TEST(YaleName, Parses) {
  auto a = parseYaleName("x/yaleB01_P00A+050E-20.pgm");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->subject, "yaleB01");
  EXPECT_EQ(a->azimuth_deg, 50);
  EXPECT_EQ(a->elevation_deg, -20);
  auto b = parseYaleName("yaleB19_P00A-130E+20.pgm");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->azimuth_deg, -130);
  EXPECT_EQ(b->elevation_deg, 20);
  // Positive azimuth lights the image's left side: −x in the camera frame.
  EXPECT_LT(a->lightDirection().x(), -0.5);
  EXPECT_FALSE(parseYaleName("yaleB01_P00_Ambient.pgm"));
  EXPECT_FALSE(parseYaleName("yaleB01_P00A+050E-20.pgm.bad"));
  EXPECT_FALSE(parseYaleName("yaleB01_P00A+05xE-20.pgm"));
  // A light anywhere: decimal angles, any width, any subject name.
  auto c = parseYaleName("new/subject-7_P00A+012.5E-07.25.pgm");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->subject, "subject-7");
  EXPECT_DOUBLE_EQ(c->azimuth_deg, 12.5);
  EXPECT_DOUBLE_EQ(c->elevation_deg, -7.25);
  for (const char* bad : {"yaleB01_P00A050E-20.pgm", "yaleB01_P00A+050E20.pgm", "yaleB01_P00A+.5E+00.pgm",
                          "yaleB01_P00A+050E+00.5.pgm.bad", "yaleB01_P00A+050.E+00.pgm", "yaleB01_P00A+190E+00.pgm",
                          "yaleB01_P00A+050E+95.pgm", "_P00A+050E+00.pgm", "yaleB01_P0A+050E+00.pgm",
                          "yaleB01_P00A+050E+nan.pgm", "yaleB01_P00A+inf0E+00.pgm"})
    EXPECT_FALSE(parseYaleName(bad)) << bad;
}

// A scratch dataset folder: files made empty unless a size is given (the scanner reads no pixels).
class ScratchDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("facelight-yaleb-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_);
  }
  void TearDown() override { std::filesystem::remove_all(root_); }
  void touch(const std::string& rel) {
    std::filesystem::create_directories((root_ / rel).parent_path());
    std::ofstream(root_ / rel) << "P5\n1 1\n255\n" << '\0';
  }
  void manifest(const std::string& text) { std::ofstream(root_ / "MANIFEST.csv") << text; }
  std::filesystem::path root_;
};

TEST_F(ScratchDataset, AManifestGivesAnyAnglesAndAnySubjectNames) {
  touch("alice/alice_1.pgm");
  touch("alice/alice_2.pgm");
  touch("alice/alice_amb.pgm");
  touch("alice/alice_P00A+010E+05.pgm");
  touch("alice/broken.pgm");
  touch("alice/stray.pgm");  // in the folder, not in the manifest: counted, not read
  touch("bob/x.pgm");
  manifest(
      "\xEF\xBB\xBFsubject,file,azimuth_deg,elevation_deg,status\r\n"  // a spreadsheet's: byte-order mark, CRLF
      "alice,alice_2.pgm,-33.5,12.25,ok\n"
      "alice,alice_1.pgm,100,-40,\n"
      "alice,alice_P00A+010E+05.pgm,10.004,5,ok\n"
      "alice,alice_amb.pgm,,,ambient\n"
      "alice,broken.pgm,,,bad\n"
      "\n"
      "bob,x.pgm,0,90,ok\n");
  auto ds = scanYaleDataset(root_);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  EXPECT_TRUE(ds->fromManifest);
  EXPECT_EQ(ds->unlisted, 1u);
  ASSERT_EQ(ds->subjects.size(), 2u);
  const YaleSubject& a = ds->subjects[0];
  EXPECT_EQ(a.name, "alice");
  ASSERT_EQ(a.images.size(), 3u);  // sorted by file name
  EXPECT_EQ(a.images[0].file.filename(), "alice_1.pgm");
  EXPECT_DOUBLE_EQ(a.images[0].azimuth_deg, 100);
  EXPECT_DOUBLE_EQ(a.images[1].azimuth_deg, -33.5);
  EXPECT_DOUBLE_EQ(a.images[1].elevation_deg, 12.25);
  EXPECT_DOUBLE_EQ(a.images[2].azimuth_deg, 10.004);  // the manifest's, within 0.01° of the name's
  ASSERT_TRUE(a.ambient);
  EXPECT_EQ(a.ambient->filename(), "alice_amb.pgm");
  ASSERT_EQ(a.flaggedBad.size(), 1u);
  EXPECT_EQ(ds->subjects[1].name, "bob");
  // The landmarks are measured on the image lit nearest the camera axis (there is no A+000E+00 here).
  const YaleImage* f = mostFrontalLit(a);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->file.filename(), "alice_P00A+010E+05.pgm");
  EXPECT_EQ(mostFrontalLit(YaleSubject{}), nullptr);
}

TEST_F(ScratchDataset, WithoutAManifestTheNamesGiveTheAnglesInAnyFolder) {
  touch("carol/carol_P00A+010.5E-05.pgm");
  touch("carol/carol_P00A-020E+00.pgm");
  touch("carol/carol_P00_Ambient.pgm");
  touch("notes/readme.pgm");  // no angles in its name: not a subject's folder
  auto ds = scanYaleDataset(root_);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  EXPECT_FALSE(ds->fromManifest);
  ASSERT_EQ(ds->subjects.size(), 1u);
  EXPECT_EQ(ds->subjects[0].name, "carol");
  ASSERT_EQ(ds->subjects[0].images.size(), 2u);
  EXPECT_DOUBLE_EQ(ds->subjects[0].images[0].azimuth_deg, 10.5);  // sorted by name: "+" before "-"
  EXPECT_TRUE(ds->subjects[0].ambient);
  std::filesystem::remove_all(root_ / "carol");
  auto none = scanYaleDataset(root_);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no subject folders found"), std::string::npos) << none.error().message;
}

TEST_F(ScratchDataset, AManifestsQuotedFieldsReadAsASpreadsheetWroteThem) {
  touch("dave/dave, lit \"left\".pgm");  // a comma and quotes in the file's name
  touch("dave/plain.pgm");
  manifest(
      "\"subject\",\"file\",\"azimuth_deg\",\"elevation_deg\",\"status\"\r\n"
      "\"dave\",\"dave, lit \"\"left\"\".pgm\",\"-12.5\",\"3\",\"ok\"\r\n"
      " dave , \"plain.pgm\" ,7,\"\",\"\"\r\n");  // blanks around quotes; "" is an empty field
  auto ds = scanYaleDataset(root_);
  ASSERT_FALSE(ds.ok());  // plain.pgm's elevation is empty
  EXPECT_NE(ds.error().message.find("line 3: azimuth '7', elevation ''"), std::string::npos) << ds.error().message;
  manifest(
      "\"subject\",\"file\",\"azimuth_deg\",\"elevation_deg\",\"status\"\r\n"
      "\"dave\",\"dave, lit \"\"left\"\".pgm\",\"-12.5\",\"3\",\"ok\"\r\n"
      " dave , \"plain.pgm\" ,7,\"-8\",\"\"\r\n");
  ds = scanYaleDataset(root_);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  ASSERT_EQ(ds->subjects.size(), 1u);
  ASSERT_EQ(ds->subjects[0].images.size(), 2u);
  EXPECT_EQ(ds->subjects[0].images[0].file.filename(), "dave, lit \"left\".pgm");
  EXPECT_DOUBLE_EQ(ds->subjects[0].images[0].azimuth_deg, -12.5);
  EXPECT_EQ(ds->subjects[0].images[1].file.filename(), "plain.pgm");
  EXPECT_DOUBLE_EQ(ds->subjects[0].images[1].elevation_deg, -8);
}

TEST_F(ScratchDataset, ABadManifestLineIsAClearErrorNamingIt) {
  touch("s/a.pgm");
  touch("s/s_P00A+020E+10.pgm");
  const std::string head = "subject,file,azimuth_deg,elevation_deg,status\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {head + "s,missing.pgm,0,0,ok\n", "line 2: " + (root_ / "s" / "missing.pgm").string() + " is missing"},
      {head + "s,a.pgm,0,0\n", "line 2: 4 fields, the header has 5"},
      {head + "s,a.pgm,abc,0,ok\n", "are not angles"},
      {head + "s,a.pgm,0,91,ok\n", "are not angles"},
      {head + "s,a.pgm,,,ok\n", "are not angles"},
      {head + "s,a.pgm,0,0,dark\n", "status 'dark'"},
      {head + "../s,a.pgm,0,0,ok\n", "is not a folder name"},
      {head + "s,../s/a.pgm,0,0,ok\n", "is not a file name"},
      {head + "s,a.pgm,0,0,ok\ns,s_P00A+020E+10.pgm,20,-10,ok\n", "line 3: s_P00A+020E+10.pgm names other angles"},
      {head + "s,\"a.pgm,0,0,ok\n", "line 2: the quote opened at column 3 is not closed on its line"},
      {head + "s,\"a.pgm\"x,0,0,ok\n", "line 2: text after the quoted field closed at column 9"},
      {head + "s,a\".pgm,0,0,ok\n", "line 2: a quote inside the unquoted field 'a\".pgm'"},
      {"subject,\"file,azimuth_deg\n", "line 1: the quote opened at column 9"},
      {"subject,file,azimuth\n", "needs subject, file, azimuth_deg and elevation_deg"},
      {"", "empty"},
      {head, "lists no image"},
  };
  for (const auto& [text, want] : cases) {
    manifest(text);
    auto ds = scanYaleDataset(root_);
    ASSERT_FALSE(ds.ok()) << text;
    EXPECT_NE(ds.error().message.find(want), std::string::npos) << ds.error().message << "\nwanted: " << want;
  }
}

TEST(YaleDataset, MissingFolderIsAClearError) {
  auto r = scanYaleDataset("/nonexistent/yaleb");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no such folder"), std::string::npos);
}

TEST(YaleDataset, DevSetHasEveryImageAndTheFlaggedOnes) {
  if (!std::filesystem::exists(kDev)) GTEST_SKIP() << "shared data absent: " << kDev;
  auto ds = scanYaleDataset(kDev);
  ASSERT_TRUE(ds.ok()) << ds.error().message;
  EXPECT_TRUE(ds->fromManifest);  // its MANIFEST.csv, cross-checked against every file name
  EXPECT_EQ(ds->unlisted, 0u);
  EXPECT_EQ(ds->subjects.size(), 18u);
  EXPECT_EQ(ds->imageCount() + ds->badCount(), 18u * 64u);
  EXPECT_EQ(ds->badCount(), 18u);
  for (const auto& s : ds->subjects) {
    ASSERT_TRUE(s.ambient) << s.name;
    // Every ambient image is readable, including the 640x480 ones with a '#' comment in the header.
    auto amb = readPgm(*s.ambient);
    ASSERT_TRUE(amb.ok()) << amb.error().message;
    EXPECT_TRUE((amb->width == 168 && amb->height == 192) || (amb->width == 640 && amb->height == 480));
  }
}

}  // namespace
}  // namespace facelight::datasets

namespace facelight::datasets {
namespace {

// The convention is checked on the data itself: a flash at azimuth +70° must light the half of the image that
// cameraFromAzimuthElevation says (x < 0 → the image's left).
TEST(YaleDataset, AzimuthSignMatchesTheImages) {
  const auto file = kDev / "yaleB01" / "yaleB01_P00A+070E+00.pgm";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "shared data absent: " << file;
  auto img = readPgm(file);
  ASSERT_TRUE(img.ok()) << img.error().message;
  double left = 0, right = 0;
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) (x < img->width / 2 ? left : right) += img->pixels[y * img->width + x];
  const auto parsed = parseYaleName(file);
  ASSERT_TRUE(parsed);
  EXPECT_LT(parsed->lightDirection().x(), 0);
  EXPECT_GT(left, 3 * right);
}

}  // namespace
}  // namespace facelight::datasets
