# One good scenario and one whose SUMO network file is not a network: the
# batch records the second as failed (naming the file) and runs the first.
name: bad_file
scenarios:
  - {file: ../../../scenarios/smoke/hard_braking_lead.yaml, seeds: [0]}
  - {file: broken_network.yaml, seeds: [0]}
