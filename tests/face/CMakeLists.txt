# Face detection, landmarks, head pose, tracking. The dlib landmark model is loaded once per test binary.
facelight_add_test(face_test
  SOURCES roll_test.cpp pose_test.cpp image_test.cpp similarity_test.cpp user_shape_test.cpp
  LIBS facelight_face)
facelight_add_test(face_detector_test
  SOURCES detector_test.cpp
  LIBS facelight_face facelight_datasets)
facelight_add_benchmark(bench_face SOURCES bench_face.cpp LIBS facelight_face facelight_datasets)
