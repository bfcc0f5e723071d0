<edges>
  <edge id="ab" from="a" to="b" numLanes="3" speed="19.44" priority="2"/>
  <edge id="bc" from="b" to="c" numLanes="2" speed="19.44" priority="2"/>
  <edge id="cb" from="c" to="b" numLanes="2" speed="19.44" priority="2"/>
  <edge id="ba" from="b" to="a" numLanes="2" speed="19.44" priority="2"/>
</edges>
