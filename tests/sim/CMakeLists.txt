# The field session's generator (firmware/sim): its script against oracles.
if(NOT FACELIGHT_UNIT_TESTS_ONLY)
  facelight_add_test(session_plan_test SOURCES session_plan_test.cpp LIBS facelight_sim_session)
  # The generator: byte-identical on 1 and 2 threads, its truth self-consistent (~15 s; the face model cached).
  facelight_add_test(session_truth_test SOURCES session_truth_test.cpp LIBS facelight_sim_session)
endif()
# The unit end to end on a 10-s simulated session (session_regression.cmake): generated once per build tree (kept by
# its hash; the face model without its subject cached beside it), replayed by facelightd, measured by facelight-eval.
# Thresholds: what the session measured at commit time plus a margin (docs/field-session.md).
if(NOT FACELIGHT_UNIT_TESTS_ONLY)
  add_test(NAME field_session_regression
           COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:facelight-sim> -DDAEMON=$<TARGET_FILE:facelightd>
                   -DEVAL=$<TARGET_FILE:facelight-eval> -DDATA=${FACELIGHT_SHARED_DIR}/data/yaleb-dev
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/field_session -DCACHE=${CMAKE_BINARY_DIR}/sim-cache
                   -DSCENARIO=passing-cloud -DMEDIAN_MAX=4.5 -DP90_MAX=6.5 -DFOUND_MIN=0.97 -DDRAWN_MAX=0.5
                   -DMARKER_PCT_MAX=2.0 -DLATENCY_MAX=0.2 -DLUX_STOPS_MAX=0.5 -DCCT_MIRED_MAX=35
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/session_regression.cmake)
  set_tests_properties(field_session_regression PROPERTIES TIMEOUT 900 PROCESSORS 2 SKIP_REGULAR_EXPRESSION "SKIP: ")
endif()
