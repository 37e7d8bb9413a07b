# facelight-faceeval: detection rate, landmark consistency and speed of the face detectors on Yale B crops padded into
# a camera-sized frame, for every detector x pre-processing combination; the tracker's cost in error.
add_executable(facelight-faceeval src/main.cpp src/common.cpp src/yaleb_study.cpp src/track_study.cpp src/report.cpp)
target_include_directories(facelight-faceeval PRIVATE src)
target_link_libraries(facelight-faceeval PRIVATE facelight_face facelight_light facelight_datasets CLI11::CLI11)
