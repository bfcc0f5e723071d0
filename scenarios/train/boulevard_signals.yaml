name: train_boulevard_signals
type: boulevard
description: >
  Wide three-lane signalised boulevard (3 x 2 grid, 280 m blocks) with
  buses, trucks and motorcycles; the ego drives straight through three
  lights.
seed: 105
duration_s: 25
network:
  generate: {kind: grid, x_number: 3, y_number: 2, length_m: 280, attach_length_m: 120, lanes: 3, traffic_lights: true, speed_mps: 15.28}
ego:
  route: [left0A0, A0B0, B0C0, C0right0]
  depart_s: 55
  depart_pos_m: 10
  depart_speed_mps: 10
  lane: 1
demand:
  vehicles_per_hour: 5000
  class_mix: {passenger: 0.63, bus: 0.08, truck: 0.08, trailer: 0.04, delivery: 0.06, motorcycle: 0.08, construction: 0.03}
  near_ego: 0.6
  vehicles:
    - {id: front, route: [left0A0, A0B0, B0C0, C0right0], depart_s: 55, depart_pos_m: 35, depart_speed_mps: 10, lane: 1}
    - {id: bus_right, type: bus, route: [left0A0, A0B0, B0C0, C0right0], depart_s: 55, depart_pos_m: 30, depart_speed_mps: 9, lane: 0}
