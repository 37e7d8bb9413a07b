# facelight-shreport: SH lighting error against run time (Markdown + CSV + PNG), see render/sh/README.md.
add_executable(facelight-shreport main.cpp)
target_link_libraries(facelight-shreport PRIVATE facelight_sh facelight_sky CLI11::CLI11 opencv_imgcodecs
                                                 opencv_imgproc opencv_core facelight_build_paths)
target_compile_definitions(facelight-shreport PRIVATE FACELIGHT_SHARED_DIR=${FACELIGHT_SHARED_DIR_CALL})
