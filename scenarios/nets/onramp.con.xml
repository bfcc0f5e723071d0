<connections>
  <connection from="hw_in" to="hw_out" fromLane="0" toLane="1"/>
  <connection from="hw_in" to="hw_out" fromLane="1" toLane="2"/>
  <connection from="ramp" to="hw_out" fromLane="0" toLane="0"/>
</connections>
