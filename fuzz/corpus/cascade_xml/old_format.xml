<opencv_storage>
<plate type_id="opencv-haar-classifier">
  <size>16 8</size>
  <stages>
    <_>
      <trees>
        <_>
          <_>
            <feature><rects><_>8 2 4 3 -1.</_><_>8 3 4 1 3.</_></rects><tilted>0</tilted></feature>
            <threshold>1.69e-002</threshold>
            <left_val>-9.55e-001</left_val>
            <right_val>8.91e-001</right_val></_></_>
        <_>
          <_>
            <feature><rects><_>3 0 2 2 -1.</_><_>3 1 1 1 2.</_><_>2 1 1 1 1e-9</_></rects><tilted>1</tilted></feature>
            <threshold>0.02</threshold>
            <left_node>1</left_node>
            <right_val>0.5</right_val></_>
          <_>
            <feature><rects><_>0 0 8 8 -1.</_><_>0 0 4 8 2.</_></rects><tilted>0</tilted></feature>
            <threshold>-0.01</threshold>
            <left_val>-0.7</left_val>
            <right_val>0.3</right_val></_></_></trees>
      <stage_threshold>-1.2</stage_threshold>
      <parent>-1</parent>
      <next>-1</next></_></stages></plate>
</opencv_storage>
