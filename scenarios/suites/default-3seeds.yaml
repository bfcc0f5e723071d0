# The default suite with a third seed per scenario (36 runs): the closed-loop
# study of scripts/reproduce.sh (docs/results.md), where every planner needs
# at least three seeds per scenario for its confidence intervals. Seed 2 of
# these files is in no other suite (train uses other files, seeds >= 10).
name: default-3seeds
scenarios:
  - {file: ../default/car_following_arterial.yaml, seeds: [0, 1, 2]}
  - {file: ../default/signalised_4way_straight.yaml, seeds: [0, 1, 2]}
  - {file: ../default/unprotected_left_turn.yaml, seeds: [0, 1, 2]}
  - {file: ../default/right_turn_pedestrians.yaml, seeds: [0, 1, 2]}
  - {file: ../default/midblock_pedestrian_crossing.yaml, seeds: [0, 1, 2]}
  - {file: ../default/cut_in.yaml, seeds: [0, 1, 2]}
  - {file: ../default/hard_braking_lead.yaml, seeds: [0, 1, 2]}
  - {file: ../default/construction_zone.yaml, seeds: [0, 1, 2]}
  - {file: ../default/highway_onramp_merge.yaml, seeds: [0, 1, 2]}
  - {file: ../default/roundabout.yaml, seeds: [0, 1, 2]}
  - {file: ../default/dense_grid_rush_hour.yaml, seeds: [0, 1, 2]}
  - {file: ../default/mixed_classes.yaml, seeds: [0, 1, 2]}
