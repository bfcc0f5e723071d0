name: midblock_pedestrian_crossing
type: pedestrian_crossing
description: >
  A zebra crossing in the middle of a block (pedestrians have priority);
  several pedestrians cross in front of the approaching ego.
seed: 0
duration_s: 30
network:
  plain: {nodes: ../nets/midblock.nod.xml, edges: ../nets/midblock.edg.xml, connections: ../nets/midblock.con.xml}
ego:
  route: [wx, xe]
  depart_s: 2
  depart_pos_m: 10
  depart_speed_mps: 12
demand:
  vehicles_per_hour: 300
  near_ego: 0.5
  persons:
    - {id: walker1, from: xe, to: ex, depart_s: 4, depart_pos_m: 2, arrival_pos_m: 180}
    - {id: walker2, from: ex, to: xe, depart_s: 7, depart_pos_m: 195, arrival_pos_m: 20}
    - {id: walker3, from: xe, to: ex, depart_s: 11, depart_pos_m: 3, arrival_pos_m: 150}
    - {id: walker4, from: ex, to: xe, depart_s: 13, depart_pos_m: 196, arrival_pos_m: 50}
