<nodes>
  <!-- train_rural_two_lane_trucks: a 2.5 km country road with gentle bends. -->
  <node id="p0" x="0" y="0" type="priority"/>
  <node id="p1" x="800" y="0" type="priority"/>
  <node id="p2" x="1600" y="0" type="priority"/>
  <node id="p3" x="2400" y="0" type="priority"/>
</nodes>
