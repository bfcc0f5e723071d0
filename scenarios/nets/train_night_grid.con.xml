<connections>
  <!-- train_night_crossings_dense_pedestrians (4 x 2 signalised grid, 110 m
       blocks, 50 m arms, sidewalks and crossings): every turning link gets a
       clear view (visibility 30 m) of the crossing it passes, so that drivers
       see the crowds on the crossings early and yield smoothly (with SUMO's
       default they notice pedestrians late and brake at 9 m/s^2). Lane 0 is
       the sidewalk. -->
  <connection from="A0A1" to="A1B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A0A1" to="A1left1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A0B0" to="B0bottom1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A0B0" to="B0B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A1A0" to="A0left0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A1A0" to="A0B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A1B1" to="B1B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="A1B1" to="B1top1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0A0" to="A0A1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0A0" to="A0bottom0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0B1" to="B1C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0B1" to="B1A1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0C0" to="C0bottom2" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B0C0" to="C0C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1A1" to="A1top0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1A1" to="A1A0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1B0" to="B0A0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1B0" to="B0C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1C1" to="C1C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="B1C1" to="C1top2" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0B0" to="B0B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0B0" to="B0bottom1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0C1" to="C1D1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0C1" to="C1B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0D0" to="D0bottom3" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C0D0" to="D0D1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1B1" to="B1top1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1B1" to="B1B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1C0" to="C0B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1C0" to="C0D0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1D1" to="D1D0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="C1D1" to="D1top3" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D0C0" to="C0C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D0C0" to="C0bottom2" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D0D1" to="D1right1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D0D1" to="D1C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D1C1" to="C1top2" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D1C1" to="C1C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D1D0" to="D0C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="D1D0" to="D0right0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom0A0" to="A0B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom0A0" to="A0left0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom1B0" to="B0C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom1B0" to="B0A0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom2C0" to="C0D0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom2C0" to="C0B0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom3D0" to="D0right0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="bottom3D0" to="D0C0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="left0A0" to="A0bottom0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="left0A0" to="A0A1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="left1A1" to="A1A0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="left1A1" to="A1top0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="right0D0" to="D0D1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="right0D0" to="D0bottom3" fromLane="1" toLane="1" visibility="30"/>
  <connection from="right1D1" to="D1top3" fromLane="1" toLane="1" visibility="30"/>
  <connection from="right1D1" to="D1D0" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top0A1" to="A1left1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top0A1" to="A1B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top1B1" to="B1A1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top1B1" to="B1C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top2C1" to="C1B1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top2C1" to="C1D1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top3D1" to="D1C1" fromLane="1" toLane="1" visibility="30"/>
  <connection from="top3D1" to="D1right1" fromLane="1" toLane="1" visibility="30"/>
</connections>
