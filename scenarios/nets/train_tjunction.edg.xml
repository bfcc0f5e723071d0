<edges>
  <edge id="wj" from="w" to="j" numLanes="1" speed="13.89" priority="3"/>
  <edge id="jw" from="j" to="w" numLanes="1" speed="13.89" priority="3"/>
  <edge id="ej" from="e" to="j" numLanes="1" speed="13.89" priority="3"/>
  <edge id="je" from="j" to="e" numLanes="1" speed="13.89" priority="3"/>
  <edge id="sj" from="s" to="j" numLanes="1" speed="11.11" priority="1"/>
  <edge id="js" from="j" to="s" numLanes="1" speed="11.11" priority="1"/>
</edges>
