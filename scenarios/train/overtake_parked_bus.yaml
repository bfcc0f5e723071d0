name: train_overtake_parked_bus
type: overtake_parked_bus
description: >
  Two-lane city street with cars parked on the kerb; a bus stands at a stop
  in the ego's lane 120 m ahead and another one on the next block: the ego
  changes to the left lane to pass them.
seed: 40
duration_s: 25
network:
  generate: {kind: grid, x_number: 4, y_number: 1, length_m: 220, lanes: 2, speed_mps: 12.5}
ego:
  route: [A0B0, B0C0, C0D0]
  depart_s: 15
  depart_pos_m: 30
  depart_speed_mps: 10
  lane: 0
demand:
  vehicles_per_hour: 2800
  class_mix: {passenger: 0.7, delivery: 0.1, bus: 0.1, motorcycle: 0.05, bicycle: 0.05}
  near_ego: 0.8
  vehicles:
    - {id: left_car, route: [A0B0, B0C0, C0D0], depart_s: 15, depart_pos_m: 45, depart_speed_mps: 10, lane: 1}
    - {id: follower, type: delivery, route: [A0B0, B0C0, C0D0], depart_s: 15, depart_pos_m: 12, depart_speed_mps: 10, lane: 0}
props:
  - {id: bus_stop1, class: bus, lane: A0B0_0, pos_m: 150, blocks_lane: true}
  - {id: bus_stop2, class: bus, lane: B0C0_0, pos_m: 140, blocks_lane: true}
  - {id: parked0, class: car, lane: A0B0_0, pos_m: 40, lateral_m: -3.0}
  - {id: parked1, class: car, lane: A0B0_0, pos_m: 47, lateral_m: -3.0}
  - {id: parked2, class: car, lane: A0B0_0, pos_m: 60, lateral_m: -3.0}
  - {id: parked3, class: car, lane: A0B0_0, pos_m: 95, lateral_m: -3.0}
  - {id: parked4, class: car, lane: A0B0_0, pos_m: 102, lateral_m: -3.0}
  - {id: parked5, class: truck, lane: A0B0_0, pos_m: 185, lateral_m: -3.1}
  - {id: parked6, class: car, lane: B0C0_0, pos_m: 30, lateral_m: -3.0}
  - {id: parked7, class: car, lane: B0C0_0, pos_m: 70, lateral_m: -3.0}
  - {id: parked8, class: car, lane: B0C0_0, pos_m: 77, lateral_m: -3.0}
  - {id: parked9, class: car, lane: B0C0_0, pos_m: 180, lateral_m: -3.0}
  - {id: kiosk, class: others, lane: B0C0_0, pos_m: 120, lateral_m: -4.5, length_m: 2.0, width_m: 2.0, height_m: 2.5}
