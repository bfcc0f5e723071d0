<nodes>
  <node id="w" x="0" y="0" type="priority"/>
  <node id="m" x="300" y="0" type="priority"/>
  <node id="a" x="550" y="0" type="priority"/>
  <node id="e" x="900" y="0" type="priority"/>
  <node id="r" x="100" y="-60" type="priority"/>
</nodes>
