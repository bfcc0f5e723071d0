name: right_turn_pedestrians
type: right_turn_pedestrians
description: >
  Signalised grid with sidewalks and zebra crossings; the ego turns right
  across a crossing used by many pedestrians.
seed: 0
duration_s: 30
network:
  generate: {kind: grid, x_number: 3, y_number: 3, length_m: 160, attach_length_m: 80, lanes: 1, traffic_lights: true, sidewalks: true, crossings: true,
             connections: ../nets/right_turn_grid.con.xml}
ego:
  route: [left1A1, A1A0, A0bottom0]
  depart_s: 38
  depart_pos_m: 10
  depart_speed_mps: 8
demand:
  # Nobody else enters on left1A1: the ego is first at A1's stop line.
  exclude_origins: [left1A1]
  vehicles_per_hour: 1200
  near_ego: 0.25
  # Random walkers stay on the sidewalks of A1's north-west corner (no
  # crossing on their way), away from the crossing the ego turns across.
  pedestrians_per_hour: 700
  pedestrian_edges: [A2A1, A1left1]
  # The ego stops at A1's red (west approach) and turns right when the
  # east-west phase turns green at 45 s; so do these walkers, who reach the
  # south-arm crossing (over A1A0) during the red and step onto it at the
  # green: the ego yields to them in the turn.
  persons:
    - {id: walker_w1, from: left1A1, to: A1B1, depart_s: 36, depart_pos_m: 66, arrival_pos_m: 40}
    - {id: walker_w2, from: left1A1, to: A1B1, depart_s: 37, depart_pos_m: 64, arrival_pos_m: 60}
    - {id: walker_w3, from: left1A1, to: A1B1, depart_s: 38.5, depart_pos_m: 67, arrival_pos_m: 25}
    - {id: walker_e1, from: A1B1, to: A1A0, depart_s: 36, depart_pos_m: 4, arrival_pos_m: 30}
    - {id: walker_e2, from: A1B1, to: A1A0, depart_s: 37.5, depart_pos_m: 6, arrival_pos_m: 50}
    - {id: walker_e3, from: A1B1, to: A1A0, depart_s: 39, depart_pos_m: 3, arrival_pos_m: 20}
