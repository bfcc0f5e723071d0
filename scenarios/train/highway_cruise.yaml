name: train_highway_cruise
type: highway_cruise
description: >
  Three-lane motorway at 110 km/h: the ego cruises in the middle lane in a
  group of cars, a coach and slow trucks (held at 22-24 m/s in the right
  lane), and catches up with traffic that entered further ahead.
seed: 10
duration_s: 25
network:
  plain: {nodes: ../nets/train_highway.nod.xml, edges: ../nets/train_highway.edg.xml}
ego:
  route: [h0, h1, h2]
  depart_s: 40
  depart_pos_m: 150
  depart_speed_mps: 25
  lane: 1
demand:
  # No random trip starts on h0: the ego's group (below) is inserted there
  # without being blocked; random traffic enters on h1 ahead of it and on
  # the opposite carriageway.
  vehicles_per_hour: 6000
  class_mix: {passenger: 0.6, delivery: 0.08, truck: 0.12, trailer: 0.1, bus: 0.04, motorcycle: 0.06}
  near_ego: 0.8
  exclude_origins: [h0]
  vehicles:
    - {id: front, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 190, depart_speed_mps: 25, lane: 1}
    - {id: behind, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 115, depart_speed_mps: 25, lane: 1}
    - {id: right_truck, type: truck, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 175, depart_speed_mps: 22, lane: 0}
    - {id: right_semi, type: trailer, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 290, depart_speed_mps: 22, lane: 0}
    - {id: right_coach, type: bus, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 120, depart_speed_mps: 24, lane: 0}
    - {id: left_car, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 135, depart_speed_mps: 28, lane: 2}
    - {id: left_ahead, type: motorcycle, route: [h0, h1, h2], depart_s: 40, depart_pos_m: 240, depart_speed_mps: 27, lane: 2}
events:
  - {t_s: 0.0, kind: speed_change, vehicle: front, speed_mps: 26, decel_mps2: 1.0, duration_s: 30}
  - {t_s: 0.0, kind: speed_change, vehicle: right_truck, speed_mps: 22, decel_mps2: 1.0, duration_s: 30}
  - {t_s: 0.0, kind: speed_change, vehicle: right_semi, speed_mps: 22, decel_mps2: 1.0, duration_s: 30}
  - {t_s: 0.0, kind: speed_change, vehicle: right_coach, speed_mps: 24, decel_mps2: 1.0, duration_s: 30}
  - {t_s: 0.0, kind: speed_change, vehicle: left_ahead, speed_mps: 27, decel_mps2: 1.0, duration_s: 30}
