# The default suite's twelve scenarios with 8 seeds each (96 runs): throughput
# of a batch once worker start-up (loading libraries) is amortised.
# Used by scripts/bench.sh (BENCH_SUITE=bench/runner/default_x8.yaml).
name: default_x8
scenarios:
  - {file: ../../scenarios/default/car_following_arterial.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/signalised_4way_straight.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/unprotected_left_turn.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/right_turn_pedestrians.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/midblock_pedestrian_crossing.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/cut_in.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/hard_braking_lead.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/construction_zone.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/highway_onramp_merge.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/roundabout.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/dense_grid_rush_hour.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
  - {file: ../../scenarios/default/mixed_classes.yaml, seeds: [0, 1, 2, 3, 4, 5, 6, 7]}
