<connections>
  <!-- The right lane of ab (lane 0) ends at b: its traffic merges left. -->
  <connection from="ab" to="bc" fromLane="1" toLane="0"/>
  <connection from="ab" to="bc" fromLane="2" toLane="1"/>
  <connection from="cb" to="ba" fromLane="0" toLane="0"/>
  <connection from="cb" to="ba" fromLane="1" toLane="1"/>
</connections>
