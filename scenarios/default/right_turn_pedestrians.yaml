name: right_turn_pedestrians
type: right_turn_pedestrians
description: >
  Signalised grid with sidewalks and zebra crossings; the ego turns right
  across a crossing used by many pedestrians.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 3, y_number: 3, length_m: 120, attach_length_m: 80, lanes: 1, traffic_lights: true, sidewalks: true, crossings: true}
ego:
  route: [left1A1, A1A0, A0bottom0]
  depart_s: 38
  depart_pos_m: 10
  depart_speed_mps: 8
demand:
  vehicles_per_hour: 600
  near_ego: 0.3
  pedestrians_per_hour: 2400
  pedestrian_edges: [left1A1, A1left1, A1A0, A0A1, A1B1, B1A1, A1A2, A2A1]
