name: train_motorcycle_traffic
type: motorcycle_traffic
description: >
  Three-lane 70 km/h road with many motorcycles and mopeds weaving between
  the lanes around the ego, among cars and vans.
seed: 75
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 500, lanes: 3, speed_mps: 19.44}
ego:
  route: [A0B0, B0C0]
  depart_s: 30
  depart_pos_m: 40
  depart_speed_mps: 15
  lane: 1
demand:
  vehicles_per_hour: 4200
  class_mix: {passenger: 0.45, motorcycle: 0.3, moped: 0.12, delivery: 0.08, truck: 0.05}
  near_ego: 0.85
  vehicles:
    - {id: moto_left, type: motorcycle, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 30, depart_speed_mps: 18, lane: 2}
    - {id: moto_ahead, type: motorcycle, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 65, depart_speed_mps: 15, lane: 1}
    - {id: moped_right, type: moped, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 55, depart_speed_mps: 11, lane: 0}
events:
  - {t_s: 9.0, kind: lane_change, vehicle: moto_left, lane_offset: -1, duration_s: 4}
