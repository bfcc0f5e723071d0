name: train_random_net_mixed_pedestrians
type: random_network
description: >
  Irregular one-lane town with sidewalks (netgenerate random net, priority
  junctions): cars, vans, cyclists, mopeds and pedestrians; the ego follows
  a car and a cyclist along the major roads through six junctions.
seed: 95
duration_s: 25
network:
  generate: {kind: random, iterations: 50, length_m: 180, lanes: 1, speed_mps: 11.11, sidewalks: true, seed: 57}
ego:
  # Along major roads only (a SUMO driver who stops to yield at a minor link
  # waits until no foe at all approaches).
  route: ["-102", "108", "-295", "293", "462", "-469", "-303"]
  depart_s: 40
  depart_pos_m: 5
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 3500
  class_mix: {passenger: 0.6, delivery: 0.1, bicycle: 0.12, moped: 0.08, motorcycle: 0.05, truck: 0.05}
  near_ego: 0.85
  pedestrians_per_hour: 1000
  vehicles:
    - {id: front, route: ["-102", "108", "-295", "293", "462", "-469", "-303"], depart_s: 40, depart_pos_m: 30, depart_speed_mps: 8}
    - {id: cyclist, type: bicycle, route: ["-102", "108", "-295", "293", "462", "-469", "-303"], depart_s: 40, depart_pos_m: 60, depart_speed_mps: 5}
