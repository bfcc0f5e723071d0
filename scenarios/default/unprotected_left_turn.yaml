name: unprotected_left_turn
type: unprotected_left_turn
description: >
  The ego turns left at a signalised junction whose green is permissive:
  it must yield to a stream of oncoming cars.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 3, y_number: 3, length_m: 150, attach_length_m: 100, lanes: 1, traffic_lights: true}
ego:
  route: [left1A1, A1A2, A2top0]
  depart_s: 38
  depart_pos_m: 20
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 1600
  near_ego: 0.4
  vehicles:
    - {id: oncoming1, route: [B1A1, A1left1], depart_s: 39, depart_pos_m: 5, depart_speed_mps: 10}
    - {id: oncoming2, route: [B1A1, A1left1], depart_s: 42, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming3, route: [B1A1, A1left1], depart_s: 45, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming4, route: [B1A1, A1left1], depart_s: 47, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming5, route: [B1A1, A1left1], depart_s: 50, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming6, route: [B1A1, A1left1], depart_s: 53, depart_pos_m: 10, depart_speed_mps: 10}
