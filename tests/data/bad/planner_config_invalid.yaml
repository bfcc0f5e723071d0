# Well-typed, but GateConfig::Validate rejects it.
gate:
  max_speed_mps: -1
