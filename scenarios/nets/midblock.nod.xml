<nodes>
  <node id="w" x="0" y="0" type="priority"/>
  <node id="x" x="200" y="0" type="priority"/>
  <node id="e" x="400" y="0" type="priority"/>
</nodes>
