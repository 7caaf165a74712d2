%YAML:1.0
---
# Example intrinsics of a Basler acA1300-60gm (1280 x 1024, 5.3 um pixels) behind a 16 mm lens,
# in the OpenCV FileStorage form spancald reads (docs/conventions.md). Replace with the
# camera's own calibration (`spancal intrinsics`); the size must match the camera's ROI.
image_width: 1280
image_height: 1024
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 3019.1, 0., 640.1, 0., 3019.1, 512.1, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.08, 0.12, 0., 0., 0. ]
