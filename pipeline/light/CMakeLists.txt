# facelight_light: light estimation from a face (the thesis's method and the shading fit), the face model,
# photometric stereo, and the circular statistics and fuzzy c-means they share. Pure code: no I/O, threads or clocks.
add_library(facelight_light STATIC
  src/circular.cpp
  src/direction_map.cpp
  src/estimator.cpp
  src/face_model.cpp
  src/fcm.cpp
  src/photometric_stereo.cpp
  src/shading_estimator.cpp
  src/shape_warp.cpp
  src/thesis_estimator.cpp
  src/user_calibration.cpp
  src/user_face.cpp
)
target_include_directories(facelight_light PUBLIC include)
target_link_libraries(facelight_light PUBLIC facelight_core ${OpenCV_LIBS})
