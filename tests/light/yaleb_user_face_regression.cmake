# facelight-eval yaleb --align crop, the user's frames (no light known): each face read through its user's shape
# (--user-shape 10) turned by the pose of the user's median landmarks (--user-pose-gain 0 1) and through the user's own
# normals, albedo and depth learnt from 30 frames of the other half of the subject's images (--user-face 30).
# Asserts the thresholds and that the user face beats the user shape and pose alone on median and p90, failing at most
# one more image (measured at commit time: none fails; with two face steps yaleB03 A-130E+20 did, a light behind the
# head, "no direction explains the shading with a positive light").
# With MAP_MEDIAN_MAX / MAP_P90_MAX set, then the same estimates through the nested direction map (--direction-map nested: each subject's map learnt from
# the other subjects' estimates by the models holding neither; the second row, "shading+map"), held to MAP_MEDIAN_MAX
# / MAP_P90_MAX and to lowering the median and p90 of the row without it, failing no more images. Skips where
# ../shared is absent ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
run_eval("${OUT}.pose.json" --user-shape 10 --user-pose-gain 0 1)
if(DEFINED MAP_MEDIAN_MAX)
  run_eval("${OUT}.face.json" --user-shape 10 --user-pose-gain 0 1 --user-face 30 --direction-map nested --threads 2)
else()
  run_eval("${OUT}.face.json" --user-shape 10 --user-pose-gain 0 1 --user-face 30)
endif()
read_summary("${OUT}.pose.json" pose)
read_summary("${OUT}.face.json" face 0)
check_better("crop + user shape, pose and face, against user shape and pose" face pose 0 1)
if(NOT DEFINED MAP_MEDIAN_MAX)
  return()
endif()
file(READ "${OUT}.face.json" json)
string(JSON second GET "${json}" estimators 1 name)
if(NOT second STREQUAL "shading+map")
  message(FATAL_ERROR "the second row is '${second}', not the nested direction map's 'shading+map'")
endif()
read_summary("${OUT}.face.json" map 1)
set(MEDIAN_MAX ${MAP_MEDIAN_MAX})
set(P90_MAX ${MAP_P90_MAX})
check_better("the user run through the nested direction map, against without it" map face)
