name: train_cut_out_stopped_truck
type: cut_out
description: >
  Busy two-lane road; a broken-down truck (warning triangle behind it)
  stands in the ego's lane. The car ahead (held at 13 m/s) swerves into the
  left lane at t = 5 s, ~80 m before the truck; the ego must slow down and
  change lanes behind it.
seed: 100
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 380, lanes: 2, speed_mps: 16.67}
ego:
  route: [A0B0, B0C0]
  depart_s: 25
  depart_pos_m: 20
  depart_speed_mps: 12
  lane: 0
demand:
  vehicles_per_hour: 3200
  class_mix: {passenger: 0.72, delivery: 0.1, truck: 0.1, motorcycle: 0.05, bus: 0.03}
  near_ego: 0.85
  vehicles:
    - {id: front, route: [A0B0, B0C0], depart_s: 25, depart_pos_m: 45, depart_speed_mps: 12, lane: 0}
    - {id: follower, route: [A0B0, B0C0], depart_s: 25, depart_pos_m: 2, depart_speed_mps: 12, lane: 0}
    - {id: left_side, route: [A0B0, B0C0], depart_s: 25, depart_pos_m: 12, depart_speed_mps: 12, lane: 1}
events:
  - {t_s: 0.0, kind: speed_change, vehicle: front, speed_mps: 13, decel_mps2: 1.5, duration_s: 5}
  - {t_s: 5.0, kind: lane_change, vehicle: front, lane_offset: 1, duration_s: 6}
props:
  - {id: broken_truck, class: truck, lane: A0B0_0, pos_m: 200, blocks_lane: true}
  - {id: triangle, class: traffic_cone, lane: A0B0_0, pos_m: 195, length_m: 0.5, width_m: 0.5, height_m: 0.5}
