facelight_add_test(daemon_unit_test SOURCES marker_light_test.cpp health_test.cpp wall_clock_test.cpp diagnostics_test.cpp panel_test.cpp
  light_hold_test.cpp snapshot_test.cpp session_recorder_test.cpp front_photometry_test.cpp
  LIBS facelight_daemon facelight_recording)
# Hardware-in-the-loop: recordings through the daemon's threads (needs dlib's landmark model; the face case also
# ../shared). In the sanitizer job too: the threads, the mailbox and the shutdown are what it should see.
facelight_add_test(daemon_replay_test SOURCES daemon_replay_test.cpp
  LIBS facelight_daemon facelight_recording opencv_imgcodecs)
# The programs themselves (not in the sanitizer job, which builds no firmware programs).
if(NOT FACELIGHT_UNIT_TESTS_ONLY)
  facelight_add_test(facelightd_tool_test SOURCES facelightd_tool_test.cpp
    LIBS facelight_recording facelight_tracking opencv_core opencv_imgcodecs)
  facelight_program_paths(facelightd_tool_test FACELIGHTD facelightd FACELIGHTCTL facelightctl)
  target_include_directories(facelightd_tool_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(facelightd_tool_test facelightd facelightctl)
  # facelightd --check-board: the check against the fake V4L2 device and the fake libcamera, and the program here.
  if(TARGET facelight_libcamera)
    facelight_add_test(check_board_test SOURCES check_board_test.cpp
      LIBS facelight_daemon facelight_libcamera facelight_v4l2 facelight_recording)
    facelight_program_paths(check_board_test FACELIGHTD facelightd)
    add_dependencies(check_board_test facelightd)
  endif()
  # The back path on EGL surfaceless (llvmpipe): marker → renderer → output.
  facelight_add_test(back_path_test SOURCES back_path_test.cpp LIBS facelight_daemon_back opencv_core)
  # The quality presets' table (firmware/daemon quality_preset.hpp) against the paths' own defaults.
  facelight_add_test(quality_preset_test SOURCES quality_preset_test.cpp LIBS facelight_daemon facelight_daemon_back)
endif()

facelight_add_benchmark(bench_daemon SOURCES bench_daemon.cpp LIBS facelight_daemon facelight_recording opencv_imgcodecs)
if(TARGET facelight_daemon_back)
  facelight_add_benchmark(bench_back SOURCES bench_back.cpp LIBS facelight_daemon_back opencv_core opencv_imgproc)
endif()
if(TARGET bench_daemon)
  target_include_directories(bench_daemon PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# Under ThreadSanitizer too (ctest -L tsan, docs/testing.md): the daemon's threads (capture, IMU, estimation, render,
# diagnostics, recorder) and the HIL replays.
set_property(DIRECTORY PROPERTY LABELS tsan)
# Three checks TSan's slow start defeats, not races; ctest shows them as disabled under TSan. facelightctl --timeout
# 0.3 must end within 500 ms, and the instrumented facelightctl (~250 libraries via OpenCV) takes 0.5-1 s just to
# start. The early SIGTERM is sent once /proc shows it blocked, meant as facelightd's first instruction; TSan's runtime
# blocks every signal for a moment while it starts (seen 35 ms after the exec, long before an instrumented facelightd
# reaches main), so SIGTERM arrives with its default action. The running-daemon check's paced replay is 20 s, and its
# facelightctl round trips (each a ~1 s instrumented start) outlasted it once under load: the daemon had finished.
if(FACELIGHT_TSAN)
  set(tsan_disabled "${CMAKE_CURRENT_BINARY_DIR}/tsan_disabled.cmake")
  file(WRITE "${tsan_disabled}" [=[
set(discovered ${daemon_unit_test_TESTS} ${facelightd_tool_test_TESTS})
foreach(test Diagnostics.FacelightctlHonoursItsTimeoutEndToEnd FacelightdTool.ASigtermDuringTheStartEndsItCleanly
             FacelightdTool.FacelightctlAsksARunningDaemonAndSigtermStopsIt)
  list(FIND discovered ${test} found)
  if(found GREATER -1)
    set_tests_properties(${test} PROPERTIES DISABLED TRUE)
  endif()
endforeach()
]=])
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${tsan_disabled}")
endif()
