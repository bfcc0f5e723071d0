name: hard_braking_lead
type: hard_braking
description: >
  Two-lane arterial with traffic alongside; the lead car brakes at 8 m/s^2
  to a standstill at t = 6 s and stays stopped for 8 s.
seed: 0
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 300, lanes: 2, speed_mps: 16.7}
ego:
  route: [A0B0, B0C0]
  depart_s: 8
  depart_pos_m: 10
  depart_speed_mps: 13
  lane: 0
demand:
  vehicles_per_hour: 4000
  near_ego: 0.8
  vehicles:
    - {id: front, route: [A0B0, B0C0], depart_s: 8, depart_pos_m: 40, depart_speed_mps: 13, lane: 0}
events:
  - {t_s: 6.0, kind: brake_to, vehicle: lead, speed_mps: 0, decel_mps2: 8, duration_s: 8}
