name: train_night_crossings_dense_pedestrians
type: dense_pedestrians
description: >
  Night-out street: a signalised 4 x 2 grid with sidewalks and zebra
  crossings at every junction, crowds of pedestrians on the sidewalks and
  crossings; the ego drives straight through four lights.
seed: 65
duration_s: 24
network:
  generate: {kind: grid, x_number: 4, y_number: 2, length_m: 110, attach_length_m: 50, lanes: 1, traffic_lights: true, sidewalks: true, crossings: true,
             connections: ../nets/train_night_grid.con.xml}
ego:
  route: [left1A1, A1B1, B1C1, C1D1, D1right1]
  depart_s: 30
  depart_pos_m: 5
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 1500
  class_mix: {passenger: 0.8, delivery: 0.05, motorcycle: 0.1, bicycle: 0.05}
  near_ego: 0.5
  pedestrians_per_hour: 4500
  vehicles:
    - {id: front, route: [left1A1, A1B1, B1C1, C1D1, D1right1], depart_s: 30, depart_pos_m: 25, depart_speed_mps: 8}
