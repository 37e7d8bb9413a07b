# facelight-stageeval as a program, at --size smoke (not in the sanitizer job, which builds no firmware).
if(TARGET facelight-stageeval AND NOT FACELIGHT_UNIT_TESTS_ONLY)
  facelight_add_test(stageeval_tool_test SOURCES stageeval_tool_test.cpp)
  facelight_program_paths(stageeval_tool_test FACELIGHT_STAGEEVAL_TOOL facelight-stageeval)
  add_dependencies(stageeval_tool_test facelight-stageeval)
endif()
