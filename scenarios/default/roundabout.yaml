name: roundabout
type: roundabout
description: A single-lane four-arm roundabout; the ego enters from the east and leaves to the west, yielding to circulating traffic.
seed: 0
duration_s: 30
network:
  plain: {nodes: ../nets/roundabout.nod.xml, edges: ../nets/roundabout.edg.xml, roundabouts_guess: true}
ego:
  route: [in0, ring0, ring1, out2]
  depart_s: 15
  depart_pos_m: 30
  depart_speed_mps: 10
demand:
  vehicles_per_hour: 2000
  near_ego: 0.4
