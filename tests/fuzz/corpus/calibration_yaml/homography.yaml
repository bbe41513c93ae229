%YAML:1.0
---
description: "Decant thermal-to-RGB calibration: thermal pixel -> RGB pixel"
model: homography
thermal_to_rgb: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.98, 0.01, 12.5, -0.02, 2.01, 30.25, 1.0e-05, 2.0e-06, 1. ]
rgb_size: [ 640, 480 ]
thermal_size: [ 320, 240 ]
rms_px: 0.41
views_used: 2
views_rejected: 1
views:
   - { name: view_000, used: 1, rms_px: 0.38, reason: "" }
   - { name: view_001, used: 1, rms_px: 0.44, reason: "" }
   - { name: view_002, used: 0, rms_px: 0., reason: "board not found in thermal" }
