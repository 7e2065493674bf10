# Fig. 10 of Persson & Wahlberg: the deck heaves with a period of 10 s and an amplitude of
# 0.8 m. The drone's heave estimator (FFT of the boat's deck samples relayed over the link)
# predicts the deck over the vertical horizon; the vertical MPC uses it as its altitude
# reference. The paper's outcome: a touchdown with a safe relative vertical velocity.
name: waves
description: boat cruising at 3 m/s in 10 s / 0.8 m heave; the drone starts 60 m behind
seed: 10
duration_s: 90
boat:
  speed: 3.0
  heading_deg: 0
drone:
  x: -60
  y: 5
  z: 9
  vx: 3.0
waves:
  period_s: 10
  amplitude_m: 0.8
  phase_deg: 0
