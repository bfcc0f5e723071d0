name: dense_grid_rush_hour
type: dense_traffic
description: Rush hour in a signalised 4 x 4 grid; queues at every light, the ego crosses the grid diagonally.
seed: 0
duration_s: 35
network:
  generate: {kind: grid, x_number: 4, y_number: 4, length_m: 120, attach_length_m: 80, lanes: 2, traffic_lights: true}
ego:
  from: left1A1
  to: D2right2
  depart_s: 40
  depart_pos_m: 5
demand:
  vehicles_per_hour: 8000
  near_ego: 0.5
