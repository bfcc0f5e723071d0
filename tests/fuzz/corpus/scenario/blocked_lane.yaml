name: smoke_blocked_lane
type: blocked_lane
description: >
  Two-lane road; a construction vehicle behind a taper of cones and a barrier
  blocks the ego's lane 80 m ahead. The expert changes to the free lane.
seed: 0
duration_s: 12
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 200, lanes: 2, speed_mps: 13.89}
ego:
  route: [A0B0, B0C0]
  depart_s: 0
  depart_pos_m: 10
  depart_speed_mps: 10
  lane: 0
demand:
  vehicles:
    - {id: follower, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 0, depart_speed_mps: 10, lane: 1}
props:
  - {id: cone0, class: traffic_cone, lane: A0B0_0, pos_m: 84, lateral_m: -1.2}
  - {id: cone1, class: traffic_cone, lane: A0B0_0, pos_m: 87, lateral_m: -0.4}
  - {id: cone2, class: traffic_cone, lane: A0B0_0, pos_m: 90, lateral_m: 0.4}
  - {id: cone3, class: traffic_cone, lane: A0B0_0, pos_m: 93, lateral_m: 1.2}
  - {id: barrier0, class: barrier, lane: A0B0_0, pos_m: 96, blocks_lane: true}
  - {id: digger, class: construction_vehicle, lane: A0B0_0, pos_m: 106, blocks_lane: true}
