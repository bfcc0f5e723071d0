name: mixed_classes
type: mixed_classes
description: >
  Arterial with buses, trucks with trailers, trucks, motorcycles and bicycles
  around the ego (and a bus and a cyclist directly ahead).
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 4, y_number: 1, length_m: 250, lanes: 2, speed_mps: 16.7}
ego:
  route: [A0B0, B0C0, C0D0]
  depart_s: 25
  depart_pos_m: 5
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 3600
  class_mix: {passenger: 0.4, bus: 0.12, trailer: 0.12, truck: 0.12, motorcycle: 0.12, bicycle: 0.12}
  near_ego: 0.8
  vehicles:
    - {id: bus_ahead, type: bus, route: [A0B0, B0C0, C0D0], depart_s: 25, depart_pos_m: 60, depart_speed_mps: 10, lane: 0}
    - {id: cyclist_ahead, type: bicycle, route: [A0B0, B0C0], depart_s: 25, depart_pos_m: 35, depart_speed_mps: 5, lane: 1}
    - {id: semi_ahead, type: trailer, route: [A0B0, B0C0, C0D0], depart_s: 25, depart_pos_m: 90, depart_speed_mps: 10, lane: 1}
