%YAML:1.0
---
# Nominal intrinsics of the devkit's back IMX219 (Raspberry Pi Camera Module 2 optics, f = 3.04 mm,
# 1.12 um pixels, 1920x1080 mode: 2x2 binning of a centred 3280x1845 region scaled to 1920 wide; fx = 3.04 mm / 1.12 um · 1920/3280) in OpenCV's
# calibration format. Lens/sensor geometry, not a measured unit: replace with the per-unit calibration.
calibration_time: "nominal, from the IMX219 module geometry"
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1588.9, 0., 960.0, 0., 1588.9, 540.0, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0.16, -0.34, 0., 0., 0.21 ]
