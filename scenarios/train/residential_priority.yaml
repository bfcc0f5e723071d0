name: train_residential_priority
type: residential
description: >
  Quiet 30 km/h residential grid (80 m blocks, unsignalised junctions,
  sidewalks) with cars parked beside the sidewalks, delivery vans,
  cyclists, mopeds and pedestrians; the ego drives round a block on the
  major roads.
seed: 110
duration_s: 25
network:
  generate: {kind: grid, x_number: 5, y_number: 4, length_m: 80, lanes: 1, speed_mps: 8.33, sidewalks: true}
ego:
  # Major roads only (the north-south streets and the outer ring are the
  # priority roads; a SUMO driver who stops to yield at a minor link waits
  # until no foe at all approaches).
  route: [A1A2, A2A3, A3B3, B3C3, C3C2, C2B2]
  depart_s: 30
  depart_pos_m: 5
  depart_speed_mps: 6
demand:
  vehicles_per_hour: 2400
  class_mix: {passenger: 0.65, delivery: 0.1, bicycle: 0.12, moped: 0.08, motorcycle: 0.05}
  near_ego: 0.6
  pedestrians_per_hour: 1500
  vehicles:
    - {id: front, type: delivery, route: [A1A2, A2A3, A3B3, B3C3, C3D3], depart_s: 30, depart_pos_m: 25, depart_speed_mps: 6}
# Cars (and a van, bins, a skip) parked beside the sidewalks.
props:
  - {id: kerb0, class: car, lane: A1A2_1, pos_m: 22, lateral_m: -4.6}
  - {id: kerb1, class: car, lane: A1A2_1, pos_m: 30, lateral_m: -4.6}
  - {id: kerb2, class: car, lane: A1A2_1, pos_m: 45, lateral_m: -4.6}
  - {id: kerb3, class: car, lane: A2A3_1, pos_m: 15, lateral_m: -4.6}
  - {id: kerb4, class: truck, lane: A2A3_1, pos_m: 35, lateral_m: -4.8, length_m: 6.0, width_m: 2.2, height_m: 2.6}
  - {id: kerb5, class: car, lane: A2A3_1, pos_m: 50, lateral_m: -4.6}
  - {id: kerb6, class: car, lane: A3B3_1, pos_m: 20, lateral_m: -4.6}
  - {id: kerb7, class: car, lane: A3B3_1, pos_m: 40, lateral_m: -4.6}
  - {id: kerb8, class: car, lane: B3C3_1, pos_m: 25, lateral_m: -4.6}
  - {id: kerb9, class: car, lane: B3C3_1, pos_m: 32, lateral_m: -4.6}
  - {id: kerb10, class: car, lane: C3C2_1, pos_m: 30, lateral_m: -4.6}
  - {id: bins, class: others, lane: C3C2_1, pos_m: 50, lateral_m: -4.2, length_m: 1.2, width_m: 0.8, height_m: 1.2}
  - {id: skip, class: others, lane: C2B2_1, pos_m: 30, lateral_m: -4.8, length_m: 4.0, width_m: 1.8, height_m: 1.5}
