# A key no struct has: the gate has max_jerk_mps3, not max_jerk.
gate:
  max_jerk: 3
