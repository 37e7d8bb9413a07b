# facelight-report: every stage's error against run time, the stability suite's table and the scene policy's rows,
# from the project's own tools, in one report (docs/report.md; ./run report). The parts and their readers are a
# library so tests/report can run each part at its smoke size.
add_library(facelight_report STATIC stage_table.cpp parts.cpp)
target_include_directories(facelight_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facelight_report PUBLIC facelight_core PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
if(NOT FACELIGHT_UNIT_TESTS_ONLY)
  add_executable(facelight-report main.cpp)
  target_link_libraries(facelight-report PRIVATE facelight_report CLI11::CLI11)
endif()
