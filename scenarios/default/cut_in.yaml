name: cut_in
type: cut_in
description: >
  Three-lane arterial; a faster car in the left lane cuts into the ego's lane
  just ahead of it at t = 3 s.
seed: 0
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 300, lanes: 3, speed_mps: 22}
ego:
  route: [A0B0, B0C0]
  depart_s: 0
  depart_pos_m: 20
  depart_speed_mps: 16
  lane: 1
demand:
  vehicles_per_hour: 600
  near_ego: 0.5
  vehicles:
    - {id: cutter, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 22, depart_speed_mps: 19, lane: 2}
events:
  - {t_s: 3.0, kind: lane_change, vehicle: cutter, lane_offset: -1, duration_s: 5}
  - {t_s: 5.0, kind: brake_to, vehicle: cutter, speed_mps: 10, decel_mps2: 3, duration_s: 4}
