%YAML:1.0
---
# Nominal intrinsics of a typical UVC webcam at 1280x720: a 70 degree horizontal field of view
# (fx = 640 / tan(35 deg) = 914), principal point at the centre, mild barrel distortion. A placeholder of the right
# size and magnitude for board/uvc-dual.toml: calibrate each camera (facelight-calibrate) and replace this file.
calibration_time: "nominal, a 70-degree 1280x720 webcam"
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 914.0, 0., 640.0, 0., 914.0, 360.0, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0.05, -0.12, 0., 0., 0.05 ]
