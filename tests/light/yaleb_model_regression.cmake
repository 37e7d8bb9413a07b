# facelight-eval yaleb --model on faces the model does not hold: a face model built by facelight-facemodel from the
# dev data's first subjects (MODEL_SUBJECTS, comma-separated), every image of the others read with it — what a judge does with the
# shipped model on new faces, whose folder need not hold enough lights for photometric stereo. Asserts MEDIAN_MAX /
# P90_MAX there, that the same model is refused on a folder holding one of its own subjects, and the default model
# choice (--model auto): folds on a folder holding a subject of the shipped model, the shipped model on one that
# holds none (a subject folder under a name the model does not list), and the shipped direction map's choice there. Skips where ../shared is absent ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
string(REPLACE "," ";" MODEL_SUBJECTS "${MODEL_SUBJECTS}")
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}/new-faces" "${OUT}/with-own")
file(GLOB subjects RELATIVE "${DATA}" "${DATA}/yaleB*")
list(SORT subjects)
set(exclude "")
foreach(s IN LISTS subjects)
  list(FIND MODEL_SUBJECTS "${s}" in_model)
  if(in_model EQUAL -1)
    file(CREATE_LINK "${DATA}/${s}" "${OUT}/new-faces/${s}" SYMBOLIC)
    list(APPEND exclude "${s}")
  endif()
endforeach()
list(LENGTH exclude n_new)
if(n_new LESS 2)
  message(FATAL_ERROR "fewer than two subjects outside the model in ${DATA}")
endif()
list(GET MODEL_SUBJECTS 0 own)
file(CREATE_LINK "${DATA}/${own}" "${OUT}/with-own/${own}" SYMBOLIC)
list(GET exclude 0 other)
file(CREATE_LINK "${DATA}/${other}" "${OUT}/with-own/${other}" SYMBOLIC)
string(REPLACE ";" "," exclude_csv "${exclude}")
execute_process(COMMAND "${FACEMODEL}" --data "${DATA}" --exclude "${exclude_csv}" -o "${OUT}/model.flfm"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "facelight-facemodel failed (${rc})")
endif()
set(DEV "${DATA}")
set(DATA "${OUT}/new-faces")
run_eval("${OUT}/new-faces.json" --model "${OUT}/model.flfm")
read_summary("${OUT}/new-faces.json" new)
message("${n_new} subjects outside a model of ${MODEL_SUBJECTS}: median ${new_median}°, p90 ${new_p90}° "
        "(${new_failures} failures)")
if(new_median GREATER ${MEDIAN_MAX} OR new_p90 GREATER ${P90_MAX})
  message(FATAL_ERROR "new faces miss their thresholds: median ${new_median} > ${MEDIAN_MAX} or p90 ${new_p90} > "
                      "${P90_MAX}")
endif()
execute_process(COMMAND "${EVAL}" yaleb --data "${OUT}/with-own" --model "${OUT}/model.flfm" --estimator shading
                        --no-sweep RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "built with ${own} of .*not held out")
  message(FATAL_ERROR "a model read on its own subject ${own} was not refused (rc ${rc}): ${err}")
endif()
message("refused on its own subject: ${err}")
# --model auto: the folder of the nine is in the shipped model (all 18 dev subjects): folds, built from it.
execute_process(COMMAND "${EVAL}" yaleb --data "${OUT}/new-faces" --estimator frontal --no-sweep RESULT_VARIABLE rc
                OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "read with leave-subjects-out models \\(the shipped model holds ${other}")
  message(FATAL_ERROR "--model auto on the shipped model's own subjects did not build folds (rc ${rc}): ${out}")
endif()
file(MAKE_DIRECTORY "${OUT}/renamed")
file(CREATE_LINK "${DEV}/${other}" "${OUT}/renamed/newface01" SYMBOLIC)
execute_process(COMMAND "${EVAL}" yaleb --data "${OUT}/renamed" --estimator frontal --no-sweep RESULT_VARIABLE rc
                OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "read with the shipped model [^\n]*face_model.flfm \\(none of the data")
  message(FATAL_ERROR "--model auto on a subject the shipped model does not name did not read with it (rc ${rc}): "
                      "${out}")
endif()
message("--model auto: folds on the model's own subjects, the shipped model on another")
# --direction-map auto: the shipped map where the shipped model reads the way the map was learnt (the user run), not
# on another reading (the mean face alone).
execute_process(COMMAND "${EVAL}" yaleb --data "${OUT}/renamed" --estimator shading --no-sweep --user-shape 10
                        --user-pose-gain 0 1 --user-face 30 RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "direction map: [^\n]*direction_map.fldm \\(")
  message(FATAL_ERROR "the user run with the shipped model did not read through the shipped map (rc ${rc}): ${out}")
endif()
execute_process(COMMAND "${EVAL}" yaleb --data "${OUT}/renamed" --estimator shading --no-sweep RESULT_VARIABLE rc
                OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "direction map: none \\(the shipped map is learnt for another reading\\)")
  message(FATAL_ERROR "the mean-face run with the shipped model did not leave the map out (rc ${rc}): ${out}")
endif()
message("--direction-map auto: the shipped map on the user run it was learnt for, none on the mean face")
