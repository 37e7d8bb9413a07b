# facelight-eval yaleb --align crop --user-shape 10 on the dev data: each face read through its user's shape (the
# median landmarks of 10 other frames of the same subject, no light known). Asserts the thresholds and that the user
# shape lowers the p90 against the same crops read through the mean face's own grid. Skips where ../shared is absent
# ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
run_eval("${OUT}.grid.json")
run_eval("${OUT}.user.json" --user-shape 10)
read_summary("${OUT}.grid.json" grid)
read_summary("${OUT}.user.json" user)
check_better("crop + user shape (10 frames), against the model's own grid" user grid)
