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
  route: [left1A1, A1B1, B1B2, B2top1]
  depart_s: 15
  depart_pos_m: 20
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 800
  flows: 6
  near_ego: 0.3
  vehicles:
    - {id: oncoming1, route: [C1B1, B1A1, A1left1], depart_s: 14, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming2, route: [C1B1, B1A1, A1left1], depart_s: 17, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming3, route: [C1B1, B1A1, A1left1], depart_s: 20, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming4, route: [C1B1, B1A1, A1left1], depart_s: 23, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming5, route: [C1B1, B1A1, A1left1], depart_s: 26, depart_pos_m: 10, depart_speed_mps: 10}
    - {id: oncoming6, route: [C1B1, B1A1, A1left1], depart_s: 29, depart_pos_m: 10, depart_speed_mps: 10}
