add_executable(facelight-eval main.cpp yaleb_eval.cpp report.cpp calibration_eval.cpp synth_eval.cpp
  daemon_study.cpp direction_map_study.cpp session_eval.cpp card_eval.cpp policy_eval.cpp)
target_link_libraries(facelight-eval PRIVATE facelight_synth facelight_daemon facelight_datasets facelight_light facelight_face CLI11::CLI11 nlohmann_json::nlohmann_json
                                             ${OpenCV_LIBS} facelight_build_paths)
# --model auto: the shipped face model, read from the source tree (facelight-eval is a development tool).
target_compile_definitions(facelight-eval PRIVATE FACELIGHT_SOURCE_FACE_MODEL=${FACELIGHT_SOURCE_FACE_MODEL_CALL}
                                                  FACELIGHT_SOURCE_DIRECTION_MAP=${FACELIGHT_SOURCE_DIRECTION_MAP_CALL})
