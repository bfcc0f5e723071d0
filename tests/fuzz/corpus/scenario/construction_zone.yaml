name: construction_zone
type: blocked_lane
description: >
  The ego's lane is closed by a construction zone (a taper of cones, barriers
  and a parked construction vehicle); traffic merges into the other lane.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 300, lanes: 2, speed_mps: 13.89}
ego:
  route: [A0B0, B0C0]
  depart_s: 10
  depart_pos_m: 10
  depart_speed_mps: 10
  lane: 0
demand:
  vehicles_per_hour: 2400
  near_ego: 0.8
props:
  - {id: cone0, class: traffic_cone, lane: A0B0_0, pos_m: 140, lateral_m: -1.2}
  - {id: cone1, class: traffic_cone, lane: A0B0_0, pos_m: 144, lateral_m: -0.6}
  - {id: cone2, class: traffic_cone, lane: A0B0_0, pos_m: 148, lateral_m: 0.0}
  - {id: cone3, class: traffic_cone, lane: A0B0_0, pos_m: 152, lateral_m: 0.6}
  - {id: cone4, class: traffic_cone, lane: A0B0_0, pos_m: 156, lateral_m: 1.2}
  - {id: barrier0, class: barrier, lane: A0B0_0, pos_m: 160, blocks_lane: true}
  - {id: barrier1, class: barrier, lane: A0B0_0, pos_m: 185, yaw_deg: 90, length_m: 2.0, width_m: 0.5}
  - {id: digger, class: construction_vehicle, lane: A0B0_0, pos_m: 172, blocks_lane: true}
  - {id: cone5, class: traffic_cone, lane: A0B0_0, pos_m: 195, lateral_m: 1.2}
  - {id: barrier2, class: barrier, lane: A0B0_0, pos_m: 205, blocks_lane: true}
