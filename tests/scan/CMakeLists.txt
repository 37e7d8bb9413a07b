# Tests of the scan path (issue 29): render/mesh's scan import (each format with its colour, bad input), textures and
# mips, simplification (budget, error, seams), render/prt's version-2 asset and the find placement; and
# facelight-bake on the test scan as a user runs it (a firmware/ executable: not in the unit-tests-only job).
facelight_add_test(scan_test
  SOURCES scan_test.cpp placement_test.cpp
  LIBS facelight_scan facelight_prt facelight_mesh facelight_core)
if(NOT FACELIGHT_UNIT_TESTS_ONLY AND TARGET facelight-bake)
  facelight_add_test(bake_scan_cli_test SOURCES bake_scan_cli_test.cpp LIBS facelight_prt facelight_mesh nlohmann_json::nlohmann_json)
  facelight_program_paths(bake_scan_cli_test FACELIGHT_BAKE_TOOL facelight-bake)
  add_dependencies(bake_scan_cli_test facelight-bake)
endif()
