name: signalised_4way_straight
type: signalised_intersection
description: Signalised 3 x 3 grid; the ego drives straight through three four-way traffic lights with cross traffic.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 3, y_number: 3, length_m: 150, attach_length_m: 100, lanes: 2, traffic_lights: true}
ego:
  route: [left1A1, A1B1, B1C1, C1right1]
  depart_s: 20
  depart_pos_m: 5
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 3600
  near_ego: 0.5
