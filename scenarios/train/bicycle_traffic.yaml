name: train_bicycle_traffic
type: bicycle_traffic
description: >
  Two-lane 40 km/h street full of cyclists (and a few mopeds and buses);
  cyclists ride ahead of the ego in its lane and it passes them in the
  left lane when there is a gap.
seed: 70
duration_s: 25
network:
  generate: {kind: grid, x_number: 4, y_number: 1, length_m: 230, lanes: 2, speed_mps: 11.11}
ego:
  route: [A0B0, B0C0, C0D0]
  depart_s: 40
  depart_pos_m: 10
  depart_speed_mps: 6
  lane: 0
demand:
  vehicles_per_hour: 2600
  class_mix: {passenger: 0.4, bicycle: 0.45, moped: 0.1, bus: 0.05}
  near_ego: 0.8
  vehicles:
    - {id: cyclist1, type: bicycle, route: [A0B0, B0C0, C0D0], depart_s: 40, depart_pos_m: 30, depart_speed_mps: 5, lane: 0}
    - {id: cyclist2, type: bicycle, route: [A0B0, B0C0, C0D0], depart_s: 40, depart_pos_m: 45, depart_speed_mps: 5, lane: 0}
    - {id: cyclist3, type: bicycle, route: [A0B0, B0C0], depart_s: 40, depart_pos_m: 75, depart_speed_mps: 4.5, lane: 0}
    - {id: car_left, route: [A0B0, B0C0, C0D0], depart_s: 40, depart_pos_m: 20, depart_speed_mps: 8, lane: 1}
