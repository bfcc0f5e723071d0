name: s
scenarios:
  - {file: ok.yaml, seeds: [0, 1]}
