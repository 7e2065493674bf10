# Fig. 8 of Persson & Wahlberg: the drone returns to a boat cruising at 3 m/s and lands on it.
# The paper's outcome: the relative distance converges, once the drone is within 20 cm of the
# deck the horizontal error stays below 0.5 m, and no constraint is violated.
name: moving_boat
description: drone 20 m behind and 5 m beside a boat cruising east at 3 m/s, calm air and sea
seed: 8
duration_s: 60
boat:
  speed: 3.0
  heading_deg: 0
drone:
  x: -20
  y: 5
  z: 8
  vx: 3.0
link:
  mean_latency_ms: 75
  jitter_ms: 20
  drop_probability: 0.01
