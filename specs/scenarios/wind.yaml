# Fig. 9 (right) of Persson & Wahlberg: strong crosswind with gusts; the drone's estimator
# estimates the wind as the external acceleration a_ext = D·v_wind and the horizontal MPC is
# given it (offset-free MPC). The paper's outcome: an overshoot in δy while the estimate
# converges, then a landing with no safety violation. `wind_uncompensated.yaml` is the same
# run without the compensation.
name: wind
description: 15 m/s crosswind (towards north) with 1 m/s gusts; disturbance compensation on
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
  compensate_disturbances: true
