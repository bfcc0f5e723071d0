name: train_rural_two_lane_trucks
type: rural_road
description: >
  Winding two-lane country road at 90 km/h; the ego is stuck behind a slow
  articulated truck (no overtaking) among trucks, trailers and coaches, with
  oncoming heavy traffic in the other lane.
seed: 60
duration_s: 25
network:
  plain: {nodes: ../nets/train_rural.nod.xml, edges: ../nets/train_rural.edg.xml}
ego:
  route: [f0, f1, f2]
  depart_s: 40
  depart_pos_m: 100
  depart_speed_mps: 16
demand:
  vehicles_per_hour: 1600
  class_mix: {passenger: 0.45, truck: 0.22, trailer: 0.18, bus: 0.05, delivery: 0.06, motorcycle: 0.04}
  near_ego: 0.6
  vehicles:
    - {id: slow_truck, type: trailer, route: [f0, f1, f2], depart_s: 40, depart_pos_m: 140, depart_speed_mps: 16}
    - {id: truck_ahead, type: truck, route: [f0, f1, f2], depart_s: 40, depart_pos_m: 185, depart_speed_mps: 16}
    - {id: oncoming_truck, type: trailer, route: [b2, b1, b0], depart_s: 52, depart_pos_m: 10, depart_speed_mps: 20}
    - {id: oncoming_bus, type: bus, route: [b1, b0], depart_s: 40, depart_pos_m: 300, depart_speed_mps: 20}
events:
  - {t_s: 1.0, kind: speed_change, vehicle: slow_truck, speed_mps: 15, decel_mps2: 1.0, duration_s: 40}
