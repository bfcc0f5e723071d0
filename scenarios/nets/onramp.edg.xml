<edges>
  <edge id="hw_in" from="w" to="m" numLanes="2" speed="27.78" priority="3"/>
  <!-- 250 m with the ramp's acceleration lane (lane 0), which ends at a. -->
  <edge id="hw_acc" from="m" to="a" numLanes="3" speed="27.78" priority="3"/>
  <edge id="hw_out" from="a" to="e" numLanes="2" speed="27.78" priority="3"/>
  <edge id="ramp" from="r" to="m" numLanes="1" speed="19.44" priority="1"/>
</edges>
