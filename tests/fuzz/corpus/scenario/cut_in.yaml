name: cut_in
type: cut_in
description: >
  Busy three-lane arterial; a faster car in the left lane cuts into the
  ego's lane 5-12 m ahead of it at t = 2 s, then brakes to 10 m/s.
seed: 0
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 300, lanes: 3, speed_mps: 22}
# The ego enters with a group of named cars around it (side by side with the
# cutter, cars in the neighbouring lanes and a lead far ahead); random
# traffic enters behind them and on the next edge. The cutter starts 10 m
# ahead and 3 m/s faster, so at the cut (t = 2 s) its rear is 5-12 m ahead
# of the ego's front whatever its speed factor (tests/scenarios checks
# 2-15 m for seeds 0, 1, 2).
ego:
  route: [A0B0, B0C0]
  depart_s: 0
  depart_pos_m: 40
  depart_speed_mps: 16
  lane: 1
demand:
  vehicles_per_hour: 4500
  near_ego: 0.7
  vehicles:
    - {id: cutter, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 50, depart_speed_mps: 19, lane: 2}
    - {id: lead_far, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 95, depart_speed_mps: 16, lane: 1}
    - {id: right_ahead, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 70, depart_speed_mps: 15, lane: 0}
    - {id: right_behind, type: truck, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 30, depart_speed_mps: 15, lane: 0}
    - {id: left_behind, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 20, depart_speed_mps: 17, lane: 2}
    - {id: follower, route: [A0B0, B0C0], depart_s: 0, depart_pos_m: 15, depart_speed_mps: 16, lane: 1}
events:
  - {t_s: 2.0, kind: lane_change, vehicle: cutter, lane_offset: -1, duration_s: 5}
  - {t_s: 4.0, kind: brake_to, vehicle: cutter, speed_mps: 10, decel_mps2: 3, duration_s: 4}
