name: midblock_pedestrian_crossing
type: pedestrian_crossing
description: >
  A zebra crossing in the middle of a block (pedestrians have priority). A
  group of pedestrians starts crossing while the ego is still ~90 m away and
  keeps the crossing busy for ~12 s: the ego must slow down, stop before the
  crossing and go once it is clear (a lead car may do the same).
seed: 0
duration_s: 30
network:
  plain: {nodes: ../nets/midblock.nod.xml, edges: ../nets/midblock.edg.xml, connections: ../nets/midblock.con.xml}
ego:
  route: [wx, xe]
  depart_s: 0   # before any random trip: the ego is the first car on wx
  depart_pos_m: 10
  depart_speed_mps: 12
demand:
  vehicles_per_hour: 1200
  near_ego: 0.7
  # The crossing is at x = 200 m (lanes end at 198 m); walkers depart on the
  # sidewalk a few metres from it. The first steps onto the crossing at
  # ~6.5 s (the ego reaches it at ~12.5 s at full speed); the others follow
  # every ~2 s, most from the far (north) side so that they walk towards the
  # ego's lane.
  persons:
    - {id: walker1, from: ex, to: xe, depart_s: 1, depart_pos_m: 195, arrival_pos_m: 40}
    - {id: walker2, from: ex, to: xe, depart_s: 2.5, depart_pos_m: 195, arrival_pos_m: 30}
    - {id: walker3, from: ex, to: xe, depart_s: 4, depart_pos_m: 194, arrival_pos_m: 60}
    - {id: walker4, from: ex, to: xe, depart_s: 5.5, depart_pos_m: 195, arrival_pos_m: 50}
    - {id: walker5, from: ex, to: xe, depart_s: 7, depart_pos_m: 195, arrival_pos_m: 20}
    - {id: walker6, from: ex, to: xe, depart_s: 8.5, depart_pos_m: 194, arrival_pos_m: 70}
    - {id: walker7, from: ex, to: xe, depart_s: 10, depart_pos_m: 195, arrival_pos_m: 45}
    - {id: walker8, from: xe, to: ex, depart_s: 12, depart_pos_m: 4, arrival_pos_m: 170}
