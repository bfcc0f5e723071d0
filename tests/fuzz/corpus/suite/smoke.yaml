# Three short, cheap scenarios for the test suite (each <= 12 s after the ego enters).
name: smoke
scenarios:
  - {file: ../smoke/hard_braking_lead.yaml, seeds: [0]}
  - {file: ../smoke/blocked_lane.yaml, seeds: [0]}
  - {file: ../smoke/signalised_crossing.yaml, seeds: [0]}
