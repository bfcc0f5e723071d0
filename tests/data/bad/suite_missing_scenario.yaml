name: missing
scenarios:
  - {file: nowhere.yaml, seeds: [0]}
