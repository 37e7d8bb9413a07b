# facelight-eval's summaries and report files (firmware/eval/report.cpp): what the regression scripts and the issue's
# JSON schema rely on, checked on hand-made results; the nested direction map's schedule and mapping; and the
# evaluation on several threads against one (three dev subjects, when ../shared is there).
facelight_add_test(eval_report_test SOURCES eval_report_test.cpp direction_map_study_test.cpp yaleb_threads_test.cpp
                   ${PROJECT_SOURCE_DIR}/firmware/eval/report.cpp ${PROJECT_SOURCE_DIR}/firmware/eval/yaleb_eval.cpp
                   ${PROJECT_SOURCE_DIR}/firmware/eval/direction_map_study.cpp
                   LIBS facelight_datasets facelight_light facelight_face nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(eval_report_test PRIVATE ${PROJECT_SOURCE_DIR}/firmware/eval)
# facelight-eval session (firmware/eval/session_eval.cpp): a hand-made field session's truth and log, the errors,
# change latencies, counts and costs against the values worked out by hand; malformed input named by file:line; the
# contact sheet's size and cells and the drawn video's frames on a tiny hand-made session (a recording, drawn PNGs).
facelight_add_test(session_eval_test SOURCES session_eval_test.cpp ${PROJECT_SOURCE_DIR}/firmware/eval/session_eval.cpp
                   ${PROJECT_SOURCE_DIR}/firmware/eval/card_eval.cpp
                   LIBS facelight_core facelight_daemon facelight_recording CLI11::CLI11 nlohmann_json::nlohmann_json
                   ${OpenCV_LIBS})
target_include_directories(session_eval_test PRIVATE ${PROJECT_SOURCE_DIR}/firmware/eval)
