# Clang's thread-safety analysis (DESIGN.md §4; facelight/core/sync.hpp): one test per folder whose code locks, each
# re-running that folder's translation units from compile_commands.json through clang++ -Wthread-safety, and an
# oracle test proving the analysis is live (tests/thread_safety/violation.cpp's planted races must be refused).
# The main build's job only: the sanitizer build compiles the same sources.
if(FACELIGHT_UNIT_TESTS_ONLY)
  return()
endif()
find_program(FACELIGHT_CLANGXX NAMES clang++ clang++-14)
set(check ${CMAKE_CURRENT_SOURCE_DIR}/check.cmake)
if(NOT FACELIGHT_CLANGXX)
  message(STATUS "thread_safety tests: clang++ not found, they will skip")
  add_test(NAME thread_safety COMMAND ${CMAKE_COMMAND} -E echo "SKIP: clang++ not found (./run deps installs it)")
  set_tests_properties(thread_safety PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP:")
  return()
endif()

# The folders (one target each) with a source or header that locks through the annotated mutex (thread_safety.raw
# below makes sure nothing locks any other way, so this finds every folder with a lock).
file(GLOB_RECURSE sources LIST_DIRECTORIES false RELATIVE ${PROJECT_SOURCE_DIR}
     ${PROJECT_SOURCE_DIR}/drivers/*.[ch]pp ${PROJECT_SOURCE_DIR}/render/*.[ch]pp
     ${PROJECT_SOURCE_DIR}/firmware/*.[ch]pp)
set(folders "")
foreach(f IN LISTS sources)
  file(STRINGS ${PROJECT_SOURCE_DIR}/${f} uses REGEX "facelight/core/sync\\.hpp|FL_GUARDED_BY|FL_REQUIRES|Lock [a-z]+\\(")
  if(uses)
    string(REGEX MATCH "^[a-z]+/[a-z0-9_]+" folder ${f})
    list(APPEND folders ${folder})
  endif()
endforeach()
list(REMOVE_DUPLICATES folders)
list(SORT folders)
foreach(folder IN LISTS folders)
  string(REPLACE "/" "." name ${folder})
  add_test(NAME thread_safety.${name}
           COMMAND ${CMAKE_COMMAND} -DCLANG=${FACELIGHT_CLANGXX} -DCOMMANDS=${PROJECT_BINARY_DIR}/compile_commands.json
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DFOLDER=${folder} -P ${check})
endforeach()
# No std::mutex, std::condition_variable or std lock anywhere else in the product: the analysis cannot see them.
add_test(NAME thread_safety.raw
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DRAW_LOCKS=ON -P ${check})
add_test(NAME thread_safety.oracle
         COMMAND ${CMAKE_COMMAND} -DCLANG=${FACELIGHT_CLANGXX} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DVIOLATION=${CMAKE_CURRENT_SOURCE_DIR}/violation.cpp -P ${check})
