<connections>
  <!-- right_turn_pedestrians. The ego's right turn at A1 (left1A1 -> A1A0)
       crosses the south-arm crossing (over A1A0); it is a minor link, and a
       clear view of the crossing from 30 m lets the driver see pedestrians on
       it early and yield smoothly (with SUMO's default visibility it notices
       them late and brakes at 9 m/s^2). Lane 0 is the sidewalk. -->
  <connection from="left1A1" to="A1A0" fromLane="1" toLane="1" visibility="30"/>
  <!-- No left turn from the east into A1A0: SUMO releases a left-turner
       waiting in the junction and the ego's right turn into the same lane
       at once when the pedestrians clear, and the left-turner brakes at
       9 m/s^2. -->
  <delete from="B1A1" to="A1A0"/>
</connections>
