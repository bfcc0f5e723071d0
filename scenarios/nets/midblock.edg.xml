<edges>
  <edge id="wx" from="w" to="x" numLanes="1" speed="13.89" sidewalkWidth="2.0"/>
  <edge id="xw" from="x" to="w" numLanes="1" speed="13.89" sidewalkWidth="2.0"/>
  <edge id="xe" from="x" to="e" numLanes="1" speed="13.89" sidewalkWidth="2.0"/>
  <edge id="ex" from="e" to="x" numLanes="1" speed="13.89" sidewalkWidth="2.0"/>
</edges>
