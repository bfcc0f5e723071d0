name: train_t_junction_left_from_minor
type: t_junction_turn
description: >
  Signalised T-junction: the ego comes up the minor road between two cars,
  waits at the red while main-road traffic crosses in front of it, and
  turns left onto the main road at the green.
seed: 25
duration_s: 25
network:
  plain: {nodes: ../nets/train_tjunction_signal.nod.xml, edges: ../nets/train_tjunction.edg.xml}
ego:
  route: [sj, jw]
  depart_s: 30
  depart_pos_m: 150
  depart_speed_mps: 9
demand:
  # The minor road gets green at 45 s (the ego reaches the stop line at about
  # that time). No random trip starts on the minor road: the car ahead of the
  # ego is the only one in front of it at the light.
  exclude_origins: [sj]
  vehicles_per_hour: 900
  class_mix: {passenger: 0.7, delivery: 0.1, truck: 0.1, bus: 0.05, motorcycle: 0.05}
  near_ego: 0.0
  vehicles:
    - {id: front, route: [sj, je], depart_s: 30, depart_pos_m: 175, depart_speed_mps: 9}
    - {id: follower, route: [sj, jw], depart_s: 30, depart_pos_m: 132, depart_speed_mps: 9}
    - {id: main_w1, route: [wj, je], depart_s: 30, depart_pos_m: 330, depart_speed_mps: 13}
    - {id: main_e1, type: truck, route: [ej, jw], depart_s: 31, depart_pos_m: 350, depart_speed_mps: 12}
    - {id: main_w2, route: [wj, js], depart_s: 35, depart_pos_m: 300, depart_speed_mps: 12}
