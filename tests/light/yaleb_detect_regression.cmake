# facelight-eval yaleb --align detect (3 leave-subjects-out folds, the default pose) on the dev data: asserts issue 2's
# detect-mode target — on the faces found, a median error within EXTRA_MAX (1°) of crop alignment on the same images —
# and the detection rate. Skips where ../shared is absent ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
if(NOT EXISTS "${DATA}")
  message("SKIP: ${DATA} absent")
  return()
endif()
execute_process(COMMAND "${EVAL}" yaleb --data "${DATA}" --align detect --folds 3 --estimator shading --no-sweep
                        --json "${OUT}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "facelight-eval --align detect failed (${rc})")
endif()
file(READ "${OUT}" json)
string(JSON n GET "${json}" estimators 0 n)
string(JSON found GET "${json}" estimators 0 found)
string(JSON median GET "${json}" estimators 0 found_median_deg)
string(JSON crop GET "${json}" estimators 0 found_crop_median_deg)
math(EXPR rate_permille "1000 * ${found} / ${n}")
# CMake's math() is integer-only: compare the medians in hundredths of a degree.
math(EXPR extra_centi "0")
string(REGEX REPLACE "^([0-9]+)\\.([0-9][0-9]).*$" "\\1\\2" median_c "${median}0")
string(REGEX REPLACE "^([0-9]+)\\.([0-9][0-9]).*$" "\\1\\2" crop_c "${crop}0")
math(EXPR extra_centi "${median_c} - ${crop_c}")
message("detect: found ${found} of ${n} (${rate_permille} ‰); on them median ${median}° against ${crop}° with crop "
        "alignment (extra ${extra_centi} hundredths of a degree)")
if(rate_permille LESS ${MIN_RATE_PERMILLE})
  message(FATAL_ERROR "detection rate ${rate_permille} ‰ < ${MIN_RATE_PERMILLE} ‰")
endif()
if(extra_centi GREATER ${EXTRA_MAX_CENTI})
  message(FATAL_ERROR "alignment adds ${extra_centi} hundredths of a degree > ${EXTRA_MAX_CENTI}")
endif()
