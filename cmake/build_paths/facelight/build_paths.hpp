// The absolute paths of this build's checkout, build and shared data, kept out of the compile commands.
//
// A path macro given on the command line as a string literal (-DFACELIGHT_SHARED_DIR="/abs/../shared") puts the
// checkout's location into the compile command, and ccache's base_dir does not rewrite it: a fresh clone elsewhere
// (CI's) would miss the cache for every source of every target that has the macro. So the macros are calls
// (-DFACELIGHT_SHARED_DIR=facelight_build_paths::sharedDir()), declared here (forced in with -include by linking
// facelight_build_paths, see the top-level CMakeLists.txt) and answered by one source generated into the build dir
// (build_paths.cpp.in): that one small file is all a second clone recompiles. Each answer is a const char* to a string
// literal (no static state: safe from any static initialiser), so `std::string(MACRO) + "/x"`, `fs::path(MACRO) / "x"`
// and `<< MACRO` work as before; string-literal concatenation (MACRO "/x") does not.
#pragma once

namespace facelight_build_paths {

const char* sharedDir();           ///< FACELIGHT_SHARED_DIR: the shared/ folder beside the checkout (CMake cache)
const char* sourceDir();           ///< FACELIGHT_SOURCE_DIR: the checkout (CMAKE_SOURCE_DIR)
const char* sourceFaceModel();     ///< FACELIGHT_SOURCE_FACE_MODEL: assets/face_model.flfm in the checkout
const char* sourceDirectionMap();  ///< FACELIGHT_SOURCE_DIRECTION_MAP: assets/direction_map.fldm in the checkout

/// A built program's file, by its CMake target name: for tests that run one (facelight_program_paths(), which
/// generates this function's definition for that test binary alone). Aborts on a name it was not given.
const char* program(const char* target);

}  // namespace facelight_build_paths
