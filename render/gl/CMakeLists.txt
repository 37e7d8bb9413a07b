# facelight_gl: the GLES 3.0 renderer — camera frame background (RGB/BGR/gray/YUYV/NV12, explicit stride, converted
# in the shader), per-vertex transfer·lighting in the vertex shader, the sun as a directional light with a shadow
# map (self-shadowing and a shadow catcher that darkens the real ground), Reinhard tone mapping last.
pkg_check_modules(GLESV2 REQUIRED IMPORTED_TARGET glesv2)
add_library(facelight_gl STATIC
  src/gl_objects.cpp
  src/camera.cpp
  src/renderer.cpp
  src/scene_presets.cpp
)
target_include_directories(facelight_gl PUBLIC include PRIVATE src)
target_link_libraries(facelight_gl PUBLIC facelight_core facelight_prt facelight_sh facelight_sky facelight_mesh facelight_output facelight_tonemap PkgConfig::GLESV2)
