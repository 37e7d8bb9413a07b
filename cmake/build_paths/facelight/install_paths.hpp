// Where a program finds the data files the project ships (the face model, the direction map, models/*.flprt):
// the checkout's assets/ when the program runs from the build tree, the installed share folder otherwise.
//
// Decided at run time from the program's own file (/proc/self/exe), so the build tree, the checkout and the install
// prefix stay out of every compile command (build_paths.hpp: ccache's base_dir): they are answered by the one
// generated source (build_paths.cpp.in). Include this header where a default path is made; the declarations of
// build_paths.hpp come with linking facelight_build_paths.
#pragma once

#include <filesystem>

namespace facelight_build_paths {

const char* binaryDir();       ///< the build tree (CMAKE_BINARY_DIR)
const char* installDataDir();  ///< CMAKE_INSTALL_FULL_DATADIR/facelight: /usr/share/facelight

/// The data folder for `program` (an absolute path): `sourceAssets` when `program` lies inside `buildTree`, else
/// `installed`. Both paths are compared as weakly_canonical (symbolic links resolved where they exist), whole
/// components at a time: /work/build-x is not inside /work/build.
std::filesystem::path dataDir(const std::filesystem::path& program, const std::filesystem::path& buildTree,
                              const std::filesystem::path& sourceAssets, const std::filesystem::path& installed);

/// dataDir() for this process: its /proc/self/exe against binaryDir(), sourceDir()/assets and installDataDir().
/// Where /proc/self/exe cannot be read, the installed folder.
std::filesystem::path dataDir();

}  // namespace facelight_build_paths
