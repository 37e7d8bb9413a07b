# facelight-eval yaleb --daemon: facelightd's own front path (detect + track, landmark pose, the user face learnt
# from the frames) per subject stream. Asserts the thresholds on the frames read with the learnt user face and that
# they beat the same frames read with the mean face on median and p90, failing at most one more (measured at commit
# time: 6.14 / 13.94, 16 lost, against 6.87 / 17.75, 16 lost; 6.44 / 14.95 against 6.91 / 18.34 with the lateral
# relief 1); and that the user's pitch calibrated from the sun (geo::SunPitchCalibration, the SPA reference case's
# sun) beats learning alone on the frames read after 10 pairs on the median, its p90 within 0.5° (measured at commit
# time: 5.58 / 15.35 against 6.28 / 15.59, 30 lost both; with relief 1 5.86 / 16.11 against 6.57 / 15.92: since the
# model's subjects are pitch-aligned, learning alone's p90 can come out lower; the sun corrects the user's pitch,
# which is the median's error, not the tail's). Skips where ../shared is absent.
include(${CMAKE_CURRENT_LIST_DIR}/yaleb_eval_common.cmake)
if(NOT EXISTS "${DATA}")
  return()
endif()
execute_process(COMMAND "${EVAL}" yaleb --data "${DATA}" --daemon --json "${OUT}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "facelight-eval yaleb --daemon failed (${rc})")
endif()
read_summary("${OUT}" learnt 0)
read_summary("${OUT}" mean 1)
check_better("daemon front path, learnt user face against the mean face on the same frames" learnt mean 0 1)
read_summary("${OUT}" sun 4)
read_summary("${OUT}" nosun 5)
set(MEDIAN_MAX ${SUN_MEDIAN_MAX})
set(P90_MAX ${SUN_P90_MAX})
check_better("daemon front path, the user's pitch from the sun against learning alone on the same frames" sun nosun 0.5)
