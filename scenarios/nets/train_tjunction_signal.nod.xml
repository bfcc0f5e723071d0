<nodes>
  <!-- train_t_junction_left_from_minor: the T-junction of train_tjunction.nod.xml
       (same edges, train_tjunction.edg.xml) with a traffic light. At a priority
       T, SUMO's drivers at 0.1 s action steps wait for gaps of many seconds in
       both main-road streams, so a minor-road turn rarely happens in an episode. -->
  <node id="w" x="-500" y="0" type="priority"/>
  <node id="j" x="0" y="0" type="traffic_light"/>
  <node id="e" x="500" y="0" type="priority"/>
  <node id="s" x="0" y="-300" type="priority"/>
</nodes>
