name: broken_network
type: car_following
description: A scenario whose network file is truncated XML.
seed: 0
duration_s: 5
network:
  file: broken.net.xml
ego:
  route: [A0B0]
  depart_s: 0
  depart_speed_mps: 10
