# facelight-stageeval: error against run time of the tone mapper (render/tonemap) and of the marker pose filter
# (pipeline/tracking), each as a sweep over its knobs. CSV + Markdown; tests/stageeval runs it at --size smoke.
add_executable(facelight-stageeval main.cpp table.cpp tonemap_eval.cpp pose_filter_eval.cpp)
target_link_libraries(facelight-stageeval PRIVATE facelight_tonemap facelight_tracking CLI11::CLI11 opencv_core
                                                  opencv_imgproc opencv_imgcodecs facelight_build_paths)
target_compile_definitions(facelight-stageeval PRIVATE FACELIGHT_SHARED_DIR=${FACELIGHT_SHARED_DIR_CALL})
