name: train_bus_stop_dwell
type: bus_following
description: >
  Two-lane avenue with many buses; the bus ahead of the ego pulls up at a
  stop (t = 4 s) and dwells for 10 s: the ego waits behind it or changes
  lane around it.
seed: 45
duration_s: 25
network:
  generate: {kind: grid, x_number: 5, y_number: 1, length_m: 170, lanes: 2, speed_mps: 13.89}
ego:
  route: [A0B0, B0C0, C0D0, D0E0]
  depart_s: 20
  depart_pos_m: 10
  depart_speed_mps: 10
  lane: 0
demand:
  vehicles_per_hour: 2600
  class_mix: {passenger: 0.6, bus: 0.2, delivery: 0.1, truck: 0.05, moped: 0.05}
  near_ego: 0.75
  vehicles:
    - {id: bus_ahead, type: bus, route: [A0B0, B0C0, C0D0, D0E0], depart_s: 20, depart_pos_m: 40, depart_speed_mps: 10, lane: 0}
    - {id: bus_left, type: bus, route: [A0B0, B0C0, C0D0, D0E0], depart_s: 20, depart_pos_m: 70, depart_speed_mps: 10, lane: 1}
events:
  - {t_s: 4.0, kind: stop, vehicle: bus_ahead, decel_mps2: 2.0, duration_s: 10}
