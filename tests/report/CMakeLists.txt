# facelight-report (firmware/report): the common table's reader, Pareto front, checks and files on hand-made input
# (also in the sanitizer job); and every part of the report run at its smoke size with the programs of this build —
# the test that fails when a part's command has gone or its output no longer parses (not in the sanitizer job,
# which builds no programs).
facelight_add_test(report_table_test SOURCES stage_table_test.cpp LIBS facelight_report)
if(NOT FACELIGHT_UNIT_TESTS_ONLY AND TARGET facelight-report)
  set(programs facelight-faceeval facelight-eval facelight-imueval facelight-sun facelight-tageval facelight-stageeval
               facelight-shreport facelight-bake facelight-renderdemo facelight-sim facelightd stability_test)
  facelight_add_test(report_parts_test SOURCES parts_smoke_test.cpp LIBS facelight_report)
  set(paths "")
  foreach(p IN LISTS programs)
    string(MAKE_C_IDENTIFIER "PROGRAM_${p}" macro)
    list(APPEND paths ${macro} ${p})
  endforeach()
  facelight_program_paths(report_parts_test ${paths})
  add_dependencies(report_parts_test ${programs})
endif()
