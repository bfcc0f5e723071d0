# The default suite: twelve distinct situations a driving model must handle,
# each with two seeds (24 runs).
name: default
scenarios:
  - {file: ../default/car_following_arterial.yaml, seeds: [0, 1]}
  - {file: ../default/signalised_4way_straight.yaml, seeds: [0, 1]}
  - {file: ../default/unprotected_left_turn.yaml, seeds: [0, 1]}
  - {file: ../default/right_turn_pedestrians.yaml, seeds: [0, 1]}
  - {file: ../default/midblock_pedestrian_crossing.yaml, seeds: [0, 1]}
  - {file: ../default/cut_in.yaml, seeds: [0, 1]}
  - {file: ../default/hard_braking_lead.yaml, seeds: [0, 1]}
  - {file: ../default/construction_zone.yaml, seeds: [0, 1]}
  - {file: ../default/highway_onramp_merge.yaml, seeds: [0, 1]}
  - {file: ../default/roundabout.yaml, seeds: [0, 1]}
  - {file: ../default/dense_grid_rush_hour.yaml, seeds: [0, 1]}
  - {file: ../default/mixed_classes.yaml, seeds: [0, 1]}
