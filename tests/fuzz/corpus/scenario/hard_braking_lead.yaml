name: smoke_hard_braking_lead
type: hard_braking
description: >
  Single-lane road; the lead car 35 m ahead brakes at 9 m/s^2 to a standstill
  at t = 3 s. SUMO's expert stops behind it; a constant-velocity ego hits it.
seed: 0
duration_s: 10
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 200, lanes: 1, speed_mps: 16}
ego:
  route: [A0B0, B0C0]
  depart_s: 0
  depart_pos_m: 10
  depart_speed_mps: 12
  lane: 0
demand:
  vehicles:
    - {id: front, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 45, depart_speed_mps: 12, lane: 0}
    - {id: oncoming, route: [C0B0, B0A0], depart_s: 0, depart_pos_m: 20, depart_speed_mps: 12, lane: 0}
events:
  - {t_s: 3.0, kind: brake_to, vehicle: lead, speed_mps: 0, decel_mps2: 9, duration_s: 20}
