name: train_lane_drop_merge
type: lane_drop_merge
description: >
  Three-lane road that narrows to two: the ego's right lane ends 260 m
  ahead and it must merge left into busy traffic before the lane drop.
seed: 35
duration_s: 25
network:
  plain: {nodes: ../nets/train_lanedrop.nod.xml, edges: ../nets/train_lanedrop.edg.xml, connections: ../nets/train_lanedrop.con.xml}
ego:
  route: [ab, bc]
  depart_s: 25
  depart_pos_m: 60
  depart_speed_mps: 14
  lane: 0
demand:
  vehicles_per_hour: 3600
  class_mix: {passenger: 0.72, delivery: 0.1, truck: 0.1, motorcycle: 0.05, bus: 0.03}
  near_ego: 0.85
  vehicles:
    - {id: front, route: [ab, bc], depart_s: 25, depart_pos_m: 95, depart_speed_mps: 14, lane: 0}
    - {id: left_side, route: [ab, bc], depart_s: 25, depart_pos_m: 62, depart_speed_mps: 15, lane: 1}
    - {id: left_ahead, type: truck, route: [ab, bc], depart_s: 25, depart_pos_m: 100, depart_speed_mps: 14, lane: 1}
