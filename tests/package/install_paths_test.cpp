// The data folder's run-time choice (cmake/build_paths/facelight/install_paths.hpp): a program in the build tree
// reads the checkout's assets/, any other (the package's /usr/bin, a staged install) the installed share folder.
#include "facelight/install_paths.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;
namespace bp = facelight_build_paths;

const fs::path kAssets = "/src/facelight/assets";
const fs::path kInstalled = "/usr/share/facelight";

TEST(InstallPaths, AProgramInTheBuildTreeReadsTheCheckoutsAssets) {
  EXPECT_EQ(bp::dataDir("/work/build-x/firmware/daemon/facelightd", "/work/build-x", kAssets, kInstalled), kAssets);
  EXPECT_EQ(bp::dataDir("/work/build-x/firmware/daemon/facelightd", "/work/build-x/", kAssets, kInstalled), kAssets);
  EXPECT_EQ(bp::dataDir("/work/build-x/a/../firmware/facelightd", "/work/./build-x", kAssets, kInstalled), kAssets);
}

TEST(InstallPaths, AnInstalledProgramReadsTheShareFolder) {
  EXPECT_EQ(bp::dataDir("/usr/bin/facelightd", "/work/build-x", kAssets, kInstalled), kInstalled);
  // Whole components: a sibling whose name starts with the build tree's is not in it.
  EXPECT_EQ(bp::dataDir("/work/build-x2/firmware/daemon/facelightd", "/work/build-x", kAssets, kInstalled), kInstalled);
  EXPECT_EQ(bp::dataDir("/work/build/facelightd", "/work/build-x", kAssets, kInstalled), kInstalled);
  // A staged install (DESTDIR) outside the build tree.
  EXPECT_EQ(bp::dataDir("/tmp/stage/usr/bin/facelightd", "/work/build-x", kAssets, kInstalled), kInstalled);
  EXPECT_EQ(bp::dataDir("/usr/bin/facelightd", "", kAssets, kInstalled), kInstalled);
}

TEST(InstallPaths, SymbolicLinksAreResolvedOnBothSides) {
  const fs::path top = fs::temp_directory_path() / ("install_paths_test." + std::to_string(::getpid()));
  fs::remove_all(top);
  fs::create_directories(top / "build/bin");
  std::ofstream(top / "build/bin/prog") << "#!/bin/sh\n";
  fs::create_directory_symlink(top / "build", top / "link");
  EXPECT_EQ(bp::dataDir(top / "link/bin/prog", top / "build", kAssets, kInstalled), kAssets);
  EXPECT_EQ(bp::dataDir(top / "build/bin/prog", top / "link", kAssets, kInstalled), kAssets);
  fs::create_directories(top / "usr/bin");
  std::ofstream(top / "usr/bin/prog") << "#!/bin/sh\n";
  EXPECT_EQ(bp::dataDir(top / "usr/bin/prog", top / "link", kAssets, kInstalled), kInstalled);
  fs::remove_all(top);
}

TEST(InstallPaths, ThisTestRunsFromTheBuildTree) {
  EXPECT_EQ(bp::dataDir(), fs::path(FACELIGHT_SOURCE_DIR) / "assets");
  EXPECT_TRUE(fs::is_regular_file(bp::dataDir() / "face_model.flfm"));
  EXPECT_EQ(fs::path(bp::installDataDir()).filename(), "facelight");
  EXPECT_TRUE(fs::path(bp::installDataDir()).is_absolute());
}

}  // namespace
