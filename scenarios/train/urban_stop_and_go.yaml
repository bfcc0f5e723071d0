name: train_urban_stop_and_go
type: urban_stop_and_go
description: >
  Single-lane signalised city street (five lights, 140 m apart) in dense
  traffic; the car ahead stops and goes (brakes to 3 m/s, to a standstill,
  to 4 m/s) between the lights.
seed: 20
duration_s: 25
network:
  generate: {kind: grid, x_number: 5, y_number: 2, length_m: 140, attach_length_m: 60, lanes: 1, traffic_lights: true, speed_mps: 13.89}
ego:
  route: [left0A0, A0B0, B0C0, C0D0, D0E0, E0right0]
  depart_s: 30
  depart_pos_m: 5
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 3000
  class_mix: {passenger: 0.72, delivery: 0.1, bus: 0.05, motorcycle: 0.05, truck: 0.05, construction: 0.03}
  near_ego: 0.6
  vehicles:
    - {id: front, route: [left0A0, A0B0, B0C0, C0D0, D0E0, E0right0], depart_s: 30, depart_pos_m: 25, depart_speed_mps: 8}
events:
  - {t_s: 3.0, kind: brake_to, vehicle: lead, speed_mps: 3, decel_mps2: 3, duration_s: 2}
  - {t_s: 10.0, kind: brake_to, vehicle: lead, speed_mps: 0, decel_mps2: 3.5, duration_s: 3}
  - {t_s: 18.0, kind: brake_to, vehicle: lead, speed_mps: 4, decel_mps2: 3, duration_s: 2}
