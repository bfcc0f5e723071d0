# One short scenario for the gen round-trip test (tests/datasets/gen_test.cc).
name: gentest
scenarios:
  - {file: ../../../scenarios/smoke/hard_braking_lead.yaml, seeds: [0]}
