<nodes>
  <!-- train_t_junction_*: a priority T-junction; the main road runs west-east,
       the minor road joins from the south. -->
  <node id="w" x="-500" y="0" type="priority"/>
  <node id="j" x="0" y="0" type="priority"/>
  <node id="e" x="500" y="0" type="priority"/>
  <node id="s" x="0" y="-300" type="priority"/>
</nodes>
