name: highway_onramp_merge
type: merge
description: >
  The ego enters a busy two-lane highway from an on-ramp that becomes the
  highway's third (acceleration) lane for 250 m; it must merge left into
  the highway traffic before the lane ends.
seed: 0
duration_s: 25
network:
  plain: {nodes: ../nets/onramp.nod.xml, edges: ../nets/onramp.edg.xml, connections: ../nets/onramp.con.xml}
ego:
  route: [ramp, hw_acc, hw_out]
  depart_s: 20
  depart_pos_m: 5
  depart_speed_mps: 15
demand:
  # ~4000 vehicles/h on the highway (3600 cars, 430 trucks), plus random
  # trips, 60 % of them entering on the ramp with the ego.
  route_files: [../nets/onramp_highway.rou.xml]
  vehicles_per_hour: 1500
  class_mix: {passenger: 0.85, truck: 0.15}
  near_ego: 0.6
