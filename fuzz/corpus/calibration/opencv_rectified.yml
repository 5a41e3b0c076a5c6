%YAML:1.0
---
imageSize: [ 640, 480 ]
rms: 0.42
P1: !!opencv-matrix
   rows: 3
   cols: 4
   dt: d
   data: [ 700., 0., 319.5, 0., 0., 700., 239.5, 0., 0., 0., 1., 0. ]
P2: !!opencv-matrix
   rows: 3
   cols: 4
   dt: d
   data: [ 700., 0., 319.5, -84., 0., 700., 239.5, 0., 0., 0., 1., 0. ]
