# facelight-sim: simulated field sessions (recording + truth) for facelightd's hardware-in-the-loop replay
# (docs/field-session.md).
add_library(facelight_sim_session STATIC session.cpp session_plan.cpp)
target_include_directories(facelight_sim_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facelight_sim_session PUBLIC facelight_synth facelight_datasets facelight_board facelight_geo
                                                   facelight_motion facelight_imu facelight_recording facelight_sky
                                                   facelight_mesh facelight_prt facelight_photometry
                                                   nlohmann_json::nlohmann_json ${OpenCV_LIBS} Threads::Threads)
add_executable(facelight-sim main.cpp)
target_link_libraries(facelight-sim PRIVATE facelight_sim_session CLI11::CLI11)
target_compile_definitions(facelight-sim PRIVATE
  FACELIGHT_DEFAULT_DATA="${FACELIGHT_SHARED_DIR}/data/yaleb-dev"
  FACELIGHT_SOURCE_BOARD="${CMAKE_SOURCE_DIR}/board/devkit.toml"
  FACELIGHT_SOURCE_FACE_MODEL="${CMAKE_SOURCE_DIR}/assets/face_model.flfm")
