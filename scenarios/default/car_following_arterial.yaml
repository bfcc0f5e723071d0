name: car_following_arterial
type: car_following
description: Two-lane arterial through three priority junctions; the ego follows a lead car in moderate traffic.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 4, y_number: 1, length_m: 250, lanes: 2, speed_mps: 16.7}
ego:
  route: [A0B0, B0C0, C0D0]
  depart_s: 10
  depart_pos_m: 10
  depart_speed_mps: 12
  lane: 0
demand:
  vehicles_per_hour: 4000
  near_ego: 0.8
  vehicles:
    - {id: front, route: [A0B0, B0C0, C0D0], depart_s: 10, depart_pos_m: 45, depart_speed_mps: 12, lane: 0}
