# The closed-loop benchmark with a world model (scripts/bench.sh, stage 3):
# one fixed scenario driven by the shipped PreWorld-small behind the gate, so
# the per-decision stage times (model, render, ground truth, planning) and
# simulated s per wall s of one worker can be compared between commits.
name: model_loop
scenarios:
  - {file: ../../scenarios/default/car_following_arterial.yaml, seeds: [0]}
