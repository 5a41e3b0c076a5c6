%YAML:1.0
image_width: 640
image_height: 480
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 532.8, 0., 342.4, 0., 532.9, 233.8, 0., 0., 1. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 532.8, 0., 345.1, 0., 532.9, 233.8, 0., 0., 1. ]
T: [ -3.33, 0.03, -0.01 ]
