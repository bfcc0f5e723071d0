name: train_highway_congestion
type: highway_congestion
description: >
  Four-lane motorway in heavy traffic; a slowdown wave: the ego's leader
  brakes to 8 m/s at t = 5 s and the car ahead in the left lane to 10 m/s,
  then traffic speeds up again.
seed: 15
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 900, lanes: 4, speed_mps: 27.78}
ego:
  route: [A0B0, B0C0]
  depart_s: 30
  depart_pos_m: 60
  depart_speed_mps: 22
  lane: 2
demand:
  vehicles_per_hour: 6500
  class_mix: {passenger: 0.7, delivery: 0.06, truck: 0.1, trailer: 0.08, bus: 0.03, motorcycle: 0.03}
  near_ego: 0.85
  vehicles:
    - {id: front, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 100, depart_speed_mps: 22, lane: 2}
    - {id: left_front, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 85, depart_speed_mps: 23, lane: 3}
    - {id: right_front, type: trailer, route: [A0B0, B0C0], depart_s: 30, depart_pos_m: 110, depart_speed_mps: 20, lane: 1}
events:
  - {t_s: 5.0, kind: brake_to, vehicle: lead, speed_mps: 8, decel_mps2: 3, duration_s: 6}
  - {t_s: 6.0, kind: brake_to, vehicle: left_leader, speed_mps: 10, decel_mps2: 2.5, duration_s: 5}
