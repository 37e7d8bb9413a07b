# facelight_libcamera: the optional libcamera backend (Debian's libcamera 0.0.3) behind the FrameSource interface.
option(FACELIGHT_LIBCAMERA "Build the libcamera camera backend (needs libcamera-dev)" ON)
if(NOT FACELIGHT_LIBCAMERA)
  message(STATUS "facelight: libcamera backend disabled (FACELIGHT_LIBCAMERA=OFF)")
  return()
endif()
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
if(NOT LIBCAMERA_FOUND)
  message(STATUS "facelight: libcamera not found (apt-get install libcamera-dev): the libcamera backend is not "
                 "built; cameras use V4L2")
  return()
endif()
message(STATUS "facelight: libcamera ${LIBCAMERA_VERSION} backend enabled")
add_library(facelight_libcamera STATIC
  src/libcamera_backend.cpp
  src/libcamera_capture.cpp
  src/fake_camera.cpp
)
target_include_directories(facelight_libcamera PUBLIC include)
# libcamera's headers are third-party: their warnings are not ours.
# The seam (camera_backend.hpp) speaks libcamera's types, so its users see the headers too (as system headers).
target_include_directories(facelight_libcamera SYSTEM PUBLIC ${LIBCAMERA_INCLUDE_DIRS})
target_link_libraries(facelight_libcamera PUBLIC facelight_camera facelight_core PkgConfig::LIBCAMERA)
