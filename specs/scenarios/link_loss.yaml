# A harder case: the link between the vehicles goes down during the descent, for 4 s, in a
# gusty wind over a heaving deck. The drone's estimate of the boat goes stale after 0.5 s, the
# landing is aborted and the drone climbs to the go-around height; the boat falls back to its
# mission. After the link returns the drone re-acquires the boat and lands.
# The drone's relative sensors are off here: with the marker camera on, its fixes keep the
# boat's estimate fresh through the outage and the drone lands at 10.6 s without an abort
# (test `link_loss_with_relative_sensing_lands_through_the_outage`), so this file keeps
# showing the abort on a stale estimate.
name: link_loss
description: link outage 5-9 s (both directions) during the descent, 5 m/s gusty wind, 0.5 m heave
seed: 11
duration_s: 90
boat:
  speed: 3.0
  heading_deg: 0
drone:
  x: -20
  y: 5
  z: 8
  vx: 3.0
wind:
  speed: 5.0
  towards_deg: 120
  gust_sigma: 1.0
  gust_time_constant_s: 3.0
waves:
  period_s: 8
  amplitude_m: 0.5
link:
  mean_latency_ms: 75
  jitter_ms: 20
  drop_probability: 0.02
  outages:
    - { start_s: 5.0, end_s: 9.0 }
sensing:
  camera: { enabled: false }
  uwb: { enabled: false }
