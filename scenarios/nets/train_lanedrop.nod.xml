<nodes>
  <!-- train_lane_drop_merge: three lanes become two at b. -->
  <node id="a" x="0" y="0" type="priority"/>
  <node id="b" x="320" y="0" type="priority"/>
  <node id="c" x="1100" y="0" type="priority"/>
</nodes>
