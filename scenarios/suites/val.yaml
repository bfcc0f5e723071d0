# The validation suite: where model settings that are not weights are chosen
# (the occupancy decision margin, model/config.h OccHeadConfig::
# free_logit_margin; models/preworld-small/MODEL_CARD.md). Seven of the
# training suite's scenarios with seeds 200-213, which neither the training
# suite (10-118) nor the default (0, 1) or smoke (0) suites use, so the choice
# never looks at the held-out default suite. 7 scenarios x 2 seeds = 14 runs.
name: val
scenarios:
  - {file: ../train/highway_cruise.yaml, seeds: [200, 201]}
  - {file: ../train/urban_stop_and_go.yaml, seeds: [202, 203]}
  - {file: ../train/t_junction_left_from_minor.yaml, seeds: [204, 205]}
  - {file: ../train/overtake_parked_bus.yaml, seeds: [206, 207]}
  - {file: ../train/parking_lot_pedestrians.yaml, seeds: [208, 209]}
  - {file: ../train/random_net_signals.yaml, seeds: [210, 211]}
  - {file: ../train/boulevard_signals.yaml, seeds: [212, 213]}
