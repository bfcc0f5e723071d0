name: unknown_key
type: t
duration_s: 5
colour: red
network:
  generate: {kind: grid, x_number: 3, y_number: 1, length_m: 100, lanes: 1}
ego: {route: [A0B0, B0C0], depart_pos_m: 5, depart_speed_mps: 5}
