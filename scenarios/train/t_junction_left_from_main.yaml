name: train_t_junction_left_from_main
type: t_junction_turn
description: >
  Priority T-junction: the ego drives on the main road and turns left into
  the minor road across a stream of oncoming cars.
seed: 30
duration_s: 25
network:
  plain: {nodes: ../nets/train_tjunction.nod.xml, edges: ../nets/train_tjunction.edg.xml}
ego:
  route: [ej, js]
  depart_s: 20
  depart_pos_m: 330
  depart_speed_mps: 11
demand:
  # Random trips start only on the ego's approach (ej): the oncoming stream
  # is the named cars below. (A SUMO driver who has stopped to yield waits
  # until no foe at all approaches, so random oncoming traffic on the 500 m
  # road would hold the ego in the junction to the end of the episode.)
  exclude_origins: [sj, wj]
  vehicles_per_hour: 900
  class_mix: {passenger: 0.75, delivery: 0.1, truck: 0.05, bus: 0.05, motorcycle: 0.05}
  near_ego: 0.3
  vehicles:
    - {id: front, route: [ej, jw], depart_s: 20, depart_pos_m: 360, depart_speed_mps: 11}
    - {id: oncoming1, route: [wj, je], depart_s: 22, depart_pos_m: 360, depart_speed_mps: 13}
    - {id: oncoming2, route: [wj, je], depart_s: 24, depart_pos_m: 360, depart_speed_mps: 13}
    - {id: oncoming3, type: bus, route: [wj, je], depart_s: 26, depart_pos_m: 360, depart_speed_mps: 12}
    - {id: follower, route: [ej, jw], depart_s: 20, depart_pos_m: 312, depart_speed_mps: 11}
