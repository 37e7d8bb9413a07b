# Runs `facelight-eval synth` (rendered faces, leave-subjects-out; firmware/eval/synth_eval.hpp) on the dev data and
# asserts what the estimators measurably achieve (thresholds in tests/light/CMakeLists.txt: measured plus a margin).
# Skips where ../shared is absent: prints "SKIP: ..." (the test's SKIP_REGULAR_EXPRESSION; cmake_language(EXIT) needs
# CMake 3.29, Debian 12 has 3.25).
if(NOT EXISTS "${DATA}")
  message("SKIP: ${DATA} absent")
  return()
endif()
execute_process(COMMAND "${EVAL}" synth --data "${DATA}" --count ${COUNT} --seed ${SEED} --json "${OUT}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "facelight-eval synth failed (${rc})")
endif()
file(READ "${OUT}" json)
string(JSON n LENGTH "${json}" estimators)
math(EXPR last "${n} - 1")
set(fields median_deg p90_deg second_found count_accuracy false_second_rate overcast_precision overcast_recall)
foreach(i RANGE ${last})
  string(JSON name GET "${json}" estimators ${i} name)
  foreach(f IN LISTS fields)
    string(JSON v ERROR_VARIABLE missing GET "${json}" estimators ${i} ${f})
    if(NOT missing)
      set("${name}.${f}" ${v})
    endif()
  endforeach()
endforeach()
set(failed "")
# require(VALUE OP LIMIT TEXT): records TEXT unless VALUE OP LIMIT holds (OP: LESS, GREATER, ...); a missing value fails.
function(require value op limit text)
  if("${value}" STREQUAL "" OR NOT ${value} ${op} ${limit})
    set(failed ${failed} "${text}: ${value} is not ${op} ${limit}" PARENT_SCOPE)
  endif()
endfunction()
# The shading estimator beats the thesis's and the fixed frontal guess on the primary light in every scenario.
foreach(s sun sun-sky overcast two-lights head-rotation head-turn-view)
  set(sh "${shading/${s}.median_deg}")
  message("${s}: shading median ${sh}° (p90 ${shading/${s}.p90_deg}°), thesis ${thesis/${s}.median_deg}°, "
          "frontal ${frontal/${s}.median_deg}°")
  require("${sh}" LESS "${thesis/${s}.median_deg}" "${s}: shading median vs thesis")
  require("${sh}" LESS "${frontal/${s}.median_deg}" "${s}: shading median vs frontal")
endforeach()
require("${shading/sun.median_deg}" LESS ${SUN_MEDIAN_MAX} "sun: shading median")
require("${shading/sun.p90_deg}" LESS ${SUN_P90_MAX} "sun: shading p90")
require("${shading/sun-sky.median_deg}" LESS ${SKY_MEDIAN_MAX} "sun-sky: shading median")
require("${shading/head-rotation.median_deg}" LESS ${ROTATION_MEDIAN_MAX} "head-rotation: shading median")
require("${shading/overcast.median_deg}" LESS ${OVERCAST_MEDIAN_MAX} "overcast: shading light-vector median")
# A turned head in the camera's own view: registered as a turned head (weak perspective with the model's depth), the
# estimate beats reading it through the in-plane similarity.
message("head-turn-view: shading ${shading/head-turn-view.median_deg}° / ${shading/head-turn-view.p90_deg}°, "
        "in-plane registration ${shading-flat/head-turn-view.median_deg}° / ${shading-flat/head-turn-view.p90_deg}°")
require("${shading/head-turn-view.median_deg}" LESS ${ROTATION_MEDIAN_MAX} "head-turn-view: shading median")
require("${shading/head-turn-view.p90_deg}" LESS ${TURN_VIEW_P90_MAX} "head-turn-view: shading p90")
require("${shading/head-turn-view.median_deg}" LESS "${shading-flat/head-turn-view.median_deg}"
        "head-turn-view: 3-D registration vs in-plane")
require("${shading/head-turn-view.p90_deg}" LESS "${shading-flat/head-turn-view.p90_deg}"
        "head-turn-view: 3-D registration p90 vs in-plane")
# maxLights = 2: finds the second light in a stated fraction, without inventing one on a single sun too often.
message("two-lights: shading-l2 found the second light in ${shading-l2/two-lights.second_found} of the frames, "
        "count = 2 in ${shading-l2/two-lights.count_accuracy}; false second light on sun: "
        "${shading-l2/sun.false_second_rate}")
require("${shading-l2/two-lights.second_found}" GREATER_EQUAL ${SECOND_FOUND_MIN} "two-lights: shading-l2 second found")
require("${shading-l2/sun.false_second_rate}" LESS_EQUAL ${FALSE_SECOND_MAX} "sun: shading-l2 false second light")
# The overcast flag (positives: the overcast frames; negatives: the other scenarios).
message("overcast flag: shading precision ${shading/sun.overcast_precision}, recall ${shading/sun.overcast_recall}")
require("${shading/sun.overcast_precision}" GREATER_EQUAL ${OVERCAST_PRECISION_MIN} "overcast flag precision")
require("${shading/sun.overcast_recall}" GREATER_EQUAL ${OVERCAST_RECALL_MIN} "overcast flag recall")
if(failed)
  string(REPLACE ";" "\n  " text "${failed}")
  message(FATAL_ERROR "synth regression:\n  ${text}")
endif()
message("synth regression: all thresholds hold")
