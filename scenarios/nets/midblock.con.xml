<connections>
  <crossing node="x" edges="xe ex" priority="true"/>
  <!-- The zebra makes the through links minor ("m"): vehicles slow to see
       foes within `visibility` of the crossing. A clear view from 40 m lets
       them see pedestrians early and yield without emergency braking. -->
  <connection from="wx" to="xe" fromLane="1" toLane="1" visibility="40"/>
  <connection from="ex" to="xw" fromLane="1" toLane="1" visibility="40"/>
</connections>
