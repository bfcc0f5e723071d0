name: train_construction_left_lane_closed
type: construction_zone
description: >
  Three-lane road; roadworks close the left lane for 130 m (a taper of
  cones, barriers along the lane, a digger, a parked flatbed trailer and a
  site cabin) and slow construction vehicles drive in the traffic; the ego
  starts in the left lane and merges right.
seed: 50
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 420, lanes: 3, speed_mps: 16.67}
ego:
  route: [A0B0, B0C0]
  depart_s: 20
  depart_pos_m: 40
  depart_speed_mps: 12
  lane: 2
demand:
  vehicles_per_hour: 3000
  class_mix: {passenger: 0.65, construction: 0.1, truck: 0.1, trailer: 0.05, delivery: 0.1}
  near_ego: 0.8
  vehicles:
    - {id: site_truck, type: construction, route: [A0B0, B0C0], depart_s: 20, depart_pos_m: 90, depart_speed_mps: 7, lane: 0}
props:
  - {id: cone0, class: traffic_cone, lane: A0B0_2, pos_m: 170, lateral_m: 1.3}
  - {id: cone1, class: traffic_cone, lane: A0B0_2, pos_m: 175, lateral_m: 0.8}
  - {id: cone2, class: traffic_cone, lane: A0B0_2, pos_m: 180, lateral_m: 0.3}
  - {id: cone3, class: traffic_cone, lane: A0B0_2, pos_m: 185, lateral_m: -0.2}
  - {id: cone4, class: traffic_cone, lane: A0B0_2, pos_m: 190, lateral_m: -0.7}
  - {id: cone5, class: traffic_cone, lane: A0B0_2, pos_m: 195, lateral_m: -1.2}
  - {id: barrier0, class: barrier, lane: A0B0_2, pos_m: 200, blocks_lane: true}
  - {id: barrier1, class: barrier, lane: A0B0_2, pos_m: 212, lateral_m: -1.2, length_m: 2.0, width_m: 0.4}
  - {id: barrier2, class: barrier, lane: A0B0_2, pos_m: 226, lateral_m: -1.2, length_m: 2.0, width_m: 0.4}
  - {id: digger, class: construction_vehicle, lane: A0B0_2, pos_m: 236, blocks_lane: true}
  - {id: barrier3, class: barrier, lane: A0B0_2, pos_m: 250, lateral_m: -1.2, length_m: 2.0, width_m: 0.4}
  - {id: flatbed, class: trailer, lane: A0B0_2, pos_m: 268, blocks_lane: true}
  - {id: barrier4, class: barrier, lane: A0B0_2, pos_m: 284, lateral_m: -1.2, length_m: 2.0, width_m: 0.4}
  - {id: cabin, class: others, lane: A0B0_2, pos_m: 292, length_m: 6.0, width_m: 2.4, height_m: 2.6, blocks_lane: true}
  - {id: barrier5, class: barrier, lane: A0B0_2, pos_m: 300, blocks_lane: true}
  - {id: cone6, class: traffic_cone, lane: A0B0_2, pos_m: 306, lateral_m: -1.2}
