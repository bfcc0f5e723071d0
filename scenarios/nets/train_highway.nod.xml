<nodes>
  <!-- train_highway_*: a straight 2.4 km three-lane motorway (both carriageways). -->
  <node id="w" x="0" y="0" type="priority"/>
  <node id="m1" x="800" y="0" type="priority"/>
  <node id="m2" x="1600" y="0" type="priority"/>
  <node id="e" x="2400" y="0" type="priority"/>
</nodes>
