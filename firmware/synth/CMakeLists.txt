# facelight_synth: renderers of scenes whose truth is known exactly, shared by facelight-sim (the field session) and
# facelight-eval (synth): the face from a subject's own surface (face_render), the ground with the marker, stones and
# a trench lit by the sun and sky (ground_render, a ray caster independent of the unit's GLES renderer).
add_library(facelight_synth STATIC
  src/face_render.cpp
  src/ground_render.cpp
)
target_include_directories(facelight_synth PUBLIC include)
target_link_libraries(facelight_synth PUBLIC facelight_core facelight_light facelight_tracking facelight_sky ${OpenCV_LIBS})
