# facelightd (the unit's daemon) and facelightctl (its diagnostics client); facelight_daemon holds their parts so
# the tests drive the same threads from recordings (hardware-in-the-loop replay).
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(facelight_daemon STATIC
  src/daemon.cpp
  src/diagnostics.cpp
  src/front_path.cpp
  src/health.cpp
  src/light_hold.cpp
  src/marker_light.cpp
  src/check_board.cpp
  src/live_sources.cpp
  src/notify.cpp
  src/panel.cpp
  src/session_recorder.cpp
  src/snapshot.cpp
  src/user_learner.cpp
  src/wall_clock.cpp
)
target_include_directories(facelight_daemon PUBLIC include)
target_link_libraries(facelight_daemon PUBLIC facelight_core facelight_camera facelight_face facelight_light facelight_photometry
  facelight_geo facelight_motion facelight_board facelight_datasets facelight_v4l2 facelight_i2c facelight_imu facelight_gpio
  facelight_tracking facelight_recording facelight_scene
  nlohmann_json::nlohmann_json opencv_imgcodecs Threads::Threads PRIVATE PkgConfig::SYSTEMD)
# The cameras' libcamera driver where it is built (drivers/libcamera); without it a board's libcamera camera is an
# error naming the missing libcamera-dev.
if(TARGET facelight_libcamera)
  target_link_libraries(facelight_daemon PUBLIC facelight_libcamera)
  target_compile_definitions(facelight_daemon PRIVATE FACELIGHT_HAVE_LIBCAMERA=1)
else()
  target_compile_definitions(facelight_daemon PRIVATE FACELIGHT_HAVE_LIBCAMERA=0)
endif()

if(FACELIGHT_UNIT_TESTS_ONLY)
  return()
endif()

# The back path (marker → renderer → output): GLES through EGL, so kept out of the sanitizer job's libraries.
add_library(facelight_daemon_back STATIC src/back_path.cpp)
target_include_directories(facelight_daemon_back PUBLIC include)
target_link_libraries(facelight_daemon_back PUBLIC facelight_daemon facelight_core facelight_tracking facelight_gl facelight_output
  facelight_scene)

add_executable(facelightd src/facelightd.cpp)
# The face model's default: the installed data folder, or the checkout's assets/ run from the build tree.
target_link_libraries(facelightd PRIVATE facelight_daemon facelight_daemon_back facelight_recording CLI11::CLI11
                                         facelight_install_paths facelight_version)

add_executable(facelightctl src/facelightctl.cpp)
target_link_libraries(facelightctl PRIVATE facelight_daemon CLI11::CLI11)
# Installed by package/CMakeLists.txt (docs/package.md).
