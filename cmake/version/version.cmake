# cmake -DSOURCE_DIR=... -DOUTPUT=... -DVERSION=... -P version.cmake: writes OUTPUT, the source that answers
# facelight/version.hpp, with the commit of SOURCE_DIR's HEAD (none outside git); the file is replaced only when
# its text changes, so an unchanged commit compiles and relinks nothing.
set(commit "")
find_program(GIT git)
if(GIT)
  execute_process(COMMAND "${GIT}" -C "${SOURCE_DIR}" rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE commit RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(commit "")
  else()
    execute_process(COMMAND "${GIT}" -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                    OUTPUT_VARIABLE changes RESULT_VARIABLE rc ERROR_QUIET)
    if(rc EQUAL 0 AND NOT changes STREQUAL "")
      string(APPEND commit "+modified")
    endif()
  endif()
endif()
if(commit STREQUAL "")
  set(text "${VERSION} (commit unknown)")
else()
  set(text "${VERSION} (commit ${commit})")
endif()
file(WRITE "${OUTPUT}.tmp"
"// Generated at build time by cmake/version/version.cmake (see facelight/version.hpp).
#include \"facelight/version.hpp\"

namespace facelight_version {

const char* project() { return \"${VERSION}\"; }
const char* commit() { return \"${commit}\"; }
const char* text() { return \"${text}\"; }

}  // namespace facelight_version
")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
