name: train_spider_left_turns
type: spider_left_turn
description: >
  Signalised two-lane spider net (six arms, three rings 100 m apart): the
  ego comes in on an arm, turns left onto the middle ring and then queues
  to turn left out on the next arm across oncoming traffic (its route goes
  on with a third left turn onto the outer ring).
seed: 80
duration_s: 25
network:
  generate: {kind: spider, arms: 6, circles: 3, length_m: 100, lanes: 2, traffic_lights: true,
             connections: ../nets/train_spider6.con.xml}
ego:
  route: [D1C1, C1C6, C6D6, D6D1]
  depart_s: 93
  depart_pos_m: 20
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 2600
  class_mix: {passenger: 0.75, delivery: 0.1, bus: 0.05, truck: 0.05, motorcycle: 0.05}
  near_ego: 0.35
  vehicles:
    - {id: front, route: [D1C1, C1C6, C6C5], depart_s: 93, depart_pos_m: 45, depart_speed_mps: 10}
    - {id: oncoming1, route: [B1C1, C1D1], depart_s: 96, depart_pos_m: 5, depart_speed_mps: 10}
    - {id: oncoming2, route: [B1C1, C1D1], depart_s: 99, depart_pos_m: 5, depart_speed_mps: 10}
    - {id: oncoming3, route: [C5C6, C6C1], depart_s: 106, depart_pos_m: 20, depart_speed_mps: 10}
