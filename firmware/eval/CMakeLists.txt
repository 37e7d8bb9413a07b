add_executable(facelight-eval main.cpp yaleb_eval.cpp report.cpp calibration_eval.cpp synth_eval.cpp synth_render.cpp
  daemon_study.cpp direction_map_study.cpp)
target_link_libraries(facelight-eval PRIVATE facelight_daemon facelight_datasets facelight_light facelight_face CLI11::CLI11 nlohmann_json::nlohmann_json
                                             ${OpenCV_LIBS})
# --model auto: the shipped face model, read from the source tree (facelight-eval is a development tool).
target_compile_definitions(facelight-eval PRIVATE FACELIGHT_SOURCE_FACE_MODEL="${CMAKE_SOURCE_DIR}/assets/face_model.flfm"
                                                  FACELIGHT_SOURCE_DIRECTION_MAP="${CMAKE_SOURCE_DIR}/assets/direction_map.fldm")
