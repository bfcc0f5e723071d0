# A word where a number belongs.
gate:
  max_jerk_mps3: high
