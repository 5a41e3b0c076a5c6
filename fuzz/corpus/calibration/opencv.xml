<?xml version="1.0"?>
<opencv_storage>
<image_size>
  640 480</image_size>
<M1 type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    532.8 0. 342.4 0. 532.9 233.8 0. 0. 1.</data></M1>
<T type_id="opencv-matrix">
  <rows>3</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -3.33 0.03 -0.01</data></T>
<P1 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>700 0 319.5 0 0 700 239.5 0 0 0 1 0</data></P1>
<P2 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>700 0 320.5 -84 0 700 239.5 0 0 0 1 0</data></P2>
</opencv_storage>
