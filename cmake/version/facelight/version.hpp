// The project's version and the commit it was built from, for `--version` (facelightd).
//
// Answered by a source generated into the build tree at every build (cmake/version/version.cmake), rewritten only
// when the commit changes: the commit is in no compile command (ccache hits everywhere else) and only what links
// facelight_version relinks after a commit.
#pragma once

namespace facelight_version {

const char* project();  ///< project(VERSION) in the top-level CMakeLists.txt, e.g. "0.1.0"
const char* commit();   ///< HEAD at build time, 12 hex digits ("+modified": uncommitted changes); "" if unknown
const char* text();     ///< "PROJECT (commit COMMIT)", or "PROJECT (commit unknown)"

}  // namespace facelight_version
