# Fig. 9 (left) of Persson & Wahlberg: the same crosswind as `wind.yaml`, but the horizontal
# MPC is not given the wind estimate. The paper's outcome: a steady-state offset the MPC cannot
# remove, so the drone repeatedly plans to land, fails, and climbs to avoid violating the
# safety constraint; it does not land cleanly.
name: wind_uncompensated
description: 15 m/s crosswind (towards north) with 1 m/s gusts; disturbance compensation off
seed: 9
duration_s: 60
boat:
  speed: 3.0
  heading_deg: 0
drone:
  x: -20
  y: 5
  z: 8
  vx: 3.0
wind:
  speed: 15.0
  towards_deg: 90
  gust_sigma: 1.0
  gust_time_constant_s: 3.0
landing:
  compensate_disturbances: false
