<opencv_storage>
<cascade><stageType>BOOST</stageType><featureType>HAAR</featureType><height>6</height><width>6</width>
<featureParams><maxCatCount>0</maxCatCount></featureParams>
<stages><_><stageThreshold>-1.</stageThreshold><weakClassifiers>
<_><internalNodes>1 -1 0 0.01 0 -2 1 -0.02</internalNodes><leafValues>0.5 -0.5 1.</leafValues></_>
</weakClassifiers></_></stages>
<features>
<_><rects><_>2 0 2 2 -1.</_><_>2 0 1 1 2.</_></rects><tilted>1</tilted></_>
<_><rects><_>0 0 6 6 -1.</_><_>0 0 3 3 4.</_></rects><tilted>0</tilted></_>
</features></cascade></opencv_storage>
