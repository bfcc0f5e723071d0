<edges>
  <edge id="hw_in" from="w" to="m" numLanes="2" speed="27.78" priority="3"/>
  <edge id="hw_out" from="m" to="e" numLanes="3" speed="27.78" priority="3"/>
  <edge id="ramp" from="r" to="m" numLanes="1" speed="19.44" priority="1"/>
</edges>
