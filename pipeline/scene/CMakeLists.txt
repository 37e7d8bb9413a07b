# facelight_scene: the scene policy, what each frame needs and what it leaves out (DESIGN.md §1: "scene policy (what
# this frame needs) ─► renderer"). Pure code: no I/O, threads or clocks.
add_library(facelight_scene STATIC src/scene_policy.cpp)
target_include_directories(facelight_scene PUBLIC include)
target_link_libraries(facelight_scene PUBLIC facelight_core)
