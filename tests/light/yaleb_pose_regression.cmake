# facelight-eval yaleb --align crop with the head rotation from the landmarks (--pose wp, default gains: yaw 0.5,
# pitch 0.75) on the dev data: asserts its thresholds and that the landmark pitch lowers the median against the same
# crops read frontal, the p90 not more than 0.5° above theirs. Skips where ../shared is absent ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
run_eval("${OUT}.frontal.json")
run_eval("${OUT}.pose.json" --pose wp)
read_summary("${OUT}.frontal.json" frontal)
read_summary("${OUT}.pose.json" pose)
# A face the detector misses is read frontal, never failed: the pose run fails no image the frontal run reads (the
# estimator's own failures, e.g. yaleB02 A+095E+00 "the face is black", are the same in both).
# The pose lowers the median (the head's pitch); the p90 (lights beyond 90°) it leaves within half a degree.
check_better("crop + landmark pose, against read frontal" pose frontal 0.5)
