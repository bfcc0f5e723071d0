name: train_spider_ring_cruise
type: spider_ring
description: >
  Unsignalised two-lane spider net (five arms, four rings 110 m apart): the
  ego comes in on an arm, drives along the fourth ring through two priority
  junctions and turns in towards the centre.
seed: 85
duration_s: 25
network:
  generate: {kind: spider, arms: 5, circles: 4, length_m: 110, lanes: 2, speed_mps: 13.89,
             connections: ../nets/train_spider5.con.xml}
ego:
  route: [E1D1, D1D2, D2D3, D3C3]
  depart_s: 40
  depart_pos_m: 15
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 3200
  class_mix: {passenger: 0.7, delivery: 0.08, truck: 0.07, trailer: 0.05, bus: 0.05, motorcycle: 0.05}
  near_ego: 0.6
  vehicles:
    - {id: front, route: [E1D1, D1D2, D2D3], depart_s: 40, depart_pos_m: 45, depart_speed_mps: 10}
