# facelight-eval yaleb --align crop --lights-out on the dev data: the flash directions split in two interleaved
# halves, each fold's model built from each half, every image read with the model of the half without its light
# (other) and, the control, of the half with it (same). Asserts MEDIAN_MAX / P90_MAX on the unseen lights and that
# they cost at most GAP_MAX_CENTI hundredths of a degree of median over the control: the estimator must not depend on
# its model having seen the light (the unit's sun is never one of Yale B's flashes). Skips where ../shared is absent
# ("SKIP: ...", the test's SKIP_REGULAR_EXPRESSION).
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
run_eval("${OUT}.other.json" --lights-out other)
run_eval("${OUT}.same.json" --lights-out same)
read_summary("${OUT}.other.json" other)
read_summary("${OUT}.same.json" same)
message("unseen lights: median ${other_median}°, p90 ${other_p90}° (${other_failures} failures); the control (its "
        "light in the model): ${same_median}° / ${same_p90}° (${same_failures} failures)")
if(other_median GREATER ${MEDIAN_MAX} OR other_p90 GREATER ${P90_MAX})
  message(FATAL_ERROR "unseen lights miss their thresholds: median ${other_median} > ${MEDIAN_MAX} or p90 "
                      "${other_p90} > ${P90_MAX}")
endif()
to_centi("${other_median}" other_c)
to_centi("${same_median}" same_c)
math(EXPR gap_c "${other_c} - ${same_c}")
if(gap_c GREATER ${GAP_MAX_CENTI})
  message(FATAL_ERROR "unseen lights cost ${gap_c} hundredths of a degree of median over the control (> ${GAP_MAX_CENTI})")
endif()
# Two different models read every image in the two runs: identical summaries would mean the split was not applied.
if("${other_median}" STREQUAL "${same_median}" AND "${other_p90}" STREQUAL "${same_p90}")
  message(FATAL_ERROR "the two light halves read every image alike: the split is not applied")
endif()
if(other_failures GREATER same_failures)
  message(FATAL_ERROR "unseen lights fail more images (${other_failures}) than the control (${same_failures})")
endif()
