<edges>
  <edge id="h0" from="w" to="m1" numLanes="3" speed="30.56" priority="3"/>
  <edge id="h1" from="m1" to="m2" numLanes="3" speed="30.56" priority="3"/>
  <edge id="h2" from="m2" to="e" numLanes="3" speed="30.56" priority="3"/>
  <edge id="r2" from="e" to="m2" numLanes="3" speed="30.56" priority="3"/>
  <edge id="r1" from="m2" to="m1" numLanes="3" speed="30.56" priority="3"/>
  <edge id="r0" from="m1" to="w" numLanes="3" speed="30.56" priority="3"/>
</edges>
