name: train_random_net_signals
type: random_network
description: >
  Irregular two-lane city (netgenerate random net, every junction
  signalised): the ego crosses six junctions at odd angles in moderate
  traffic.
seed: 90
duration_s: 25
network:
  generate: {kind: random, iterations: 80, length_m: 250, lanes: 2, speed_mps: 13.89, traffic_lights: true, seed: 21}
ego:
  from: "-13"
  to: "-139"
  depart_s: 25
  depart_pos_m: 5
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 4000
  class_mix: {passenger: 0.72, delivery: 0.1, bus: 0.06, truck: 0.06, motorcycle: 0.06}
  near_ego: 0.5
  vehicles:
    - {id: front, from: "-13", to: "-139", depart_s: 25, depart_pos_m: 30, depart_speed_mps: 8}
