# facelight-eval yaleb --align crop, the user's frames (no light known): each face read through its user's shape
# (--user-shape 10) turned by the pose of the user's median landmarks (--user-pose-gain 0 1) and through the user's own
# normals, albedo and depth learnt from 30 frames of the other half of the subject's images (--user-face 30).
# Asserts the thresholds and that the user face beats the user shape and pose alone on median and p90, failing at most
# one more image (measured at commit time: none fails; with two face steps yaleB03 A-130E+20 did, a light behind the
# head, "no direction explains the shading with a positive light"). Skips where
# ../shared is absent ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
run_eval("${OUT}.pose.json" --user-shape 10 --user-pose-gain 0 1)
run_eval("${OUT}.face.json" --user-shape 10 --user-pose-gain 0 1 --user-face 30)
read_summary("${OUT}.pose.json" pose)
read_summary("${OUT}.face.json" face)
check_better("crop + user shape, pose and face, against user shape and pose" face pose 0 1)
