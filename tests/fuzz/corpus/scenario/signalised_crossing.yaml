name: smoke_signalised_intersection
type: signalised_intersection
description: >
  Small signalised grid; the ego drives straight through a traffic light with
  a little cross traffic and a few pedestrians walking on the roads' edges.
seed: 0
duration_s: 12
network:
  generate: {kind: grid, x_number: 2, y_number: 2, length_m: 80, attach_length_m: 60, lanes: 1, traffic_lights: true}
ego:
  route: [left0A0, A0B0, B0right0]
  depart_s: 5
  depart_pos_m: 5
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 600
  near_ego: 0.3
  pedestrians_per_hour: 200
  vehicles:
    - {id: front, route: [left0A0, A0B0, B0right0], depart_s: 5, depart_pos_m: 30, depart_speed_mps: 8}
    - {id: crossing1, route: [bottom0A0, A0A1, A1top0], depart_s: 4, depart_pos_m: 20, depart_speed_mps: 8}
    - {id: oncoming1, route: [right0B0, B0A0, A0left0], depart_s: 5, depart_pos_m: 10, depart_speed_mps: 8}
