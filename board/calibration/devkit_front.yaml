%YAML:1.0
---
# Nominal intrinsics of the devkit's front IMX219 (Raspberry Pi Camera Module 2 optics, f = 3.04 mm,
# 1.12 um pixels, 2x2 binned 1640x1232 mode scaled to 1280 wide and cropped to 720 rows; fx = 3.04 mm / 2.24 um · 1280/1640) in OpenCV's calibration
# format (as written by cv::FileStorage from calibrateCamera). These are the lens/sensor geometry, not a
# measured unit: run the calibration tool per unit and replace this file with its output.
calibration_time: "nominal, from the IMX219 module geometry"
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1059.2, 0., 640.0, 0., 1059.2, 360.0, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0.16, -0.34, 0., 0., 0.21 ]
