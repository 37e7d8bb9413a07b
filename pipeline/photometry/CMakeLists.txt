# facelight_photometry: the camera's response and exposure (pixel ↔ linear signal ↔ scene luminance), absolute light
# from the face's shading fit, colour temperature, sRGB ↔ CIELAB and ΔE2000, the clear-sky sun's illuminance, the
# shadow catcher's ratio and the Debevec–Malik response recovery (docs/photometry.md). Pure code.
add_library(facelight_photometry STATIC
  src/response.cpp
  src/exposure.cpp
  src/face_light.cpp
  src/colour.cpp
  src/daylight.cpp
  src/response_recovery.cpp
  src/marker_reference.cpp
)
target_include_directories(facelight_photometry PUBLIC include)
target_link_libraries(facelight_photometry PUBLIC facelight_core)
