# Beyond the paper: wind to 12 m/s with stronger gusts, heave to 1 m (the spec's bound on the
# deck), 10 % link drops with a link outage of up to 3 s during the approach, a slower and more
# variable link, standard (1 Hz, 0.5 m) boat positioning in a third of the runs, and the paper
# campaign's model error. No target yet: the report says what fails and why.
#
#   cargo run --release -p landing-sim -- campaign specs/campaigns/harsh.yaml --out-dir out/harsh
name: harsh
description: wind to 12 m/s, heave to 1 m, 10 % drops and outages, model error, 20 ms compute delay
base: ../scenarios/moving_boat.yaml
count: 1000
seed: 7
set:
  duration_s: 90
  compute: { delay: fixed, fixed_ms: 20 }
  plant.drone.vertical_drag: 0.3
  link.drop_probability: 0.1
vary:
  boat.speed: { uniform: [0, 5] }
  boat.gnss: { choice: [rtk, rtk, standard] }
  drone.x: { uniform: [-30, -15] }
  drone.y: { uniform: [-8, 8] }
  drone.z: { uniform: [6, 10] }
  drone.vx: { same_as: boat.speed }
  wind.speed: { uniform: [0, 12] }
  wind.towards_deg: { uniform: [0, 360] }
  wind.gust_sigma: { uniform: [0, 2] }
  wind.vertical_gust_sigma: { uniform: [0, 0.8] }
  waves.amplitude_m: { uniform: [0, 1] }
  waves.period_s: { uniform: [5, 12] }
  waves.phase_deg: { uniform: [0, 360] }
  link.mean_latency_ms: { log_uniform: [50, 200] }
  link.jitter_ms: { uniform: [10, 50] }
  link.outages:
    choice:
      - []
      - [{ start_s: 3, end_s: 5 }]
      - [{ start_s: 6, end_s: 9 }]
      - [{ start_s: 2, end_s: 3 }, { start_s: 8, end_s: 10 }]
  plant.drone.k_phi: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.omega_phi: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.xi_phi: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.k_theta: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.omega_theta: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.xi_theta: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.k_psi: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.tau_psi: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.k_w: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.tau_w: { scale: { uniform: [0.85, 1.15] } }
  plant.drone.drag: { scale: { uniform: [0.7, 1.3] } }
  plant.boat.k_b: { scale: { uniform: [0.85, 1.15] } }
  plant.boat.tau_b: { scale: { uniform: [0.85, 1.15] } }
  plant.boat.drag: { scale: { uniform: [0.7, 1.3] } }
  plant.drone.drag_quadratic: { uniform: [0, 0.02] }
  plant.drone.thrust_lag_s: { uniform: [0, 0.08] }
  plant.drone.ground_effect_rotor_radius_m: { uniform: [0, 0.2] }
  plant.boat.current_speed: { uniform: [0, 0.5] }
  plant.boat.current_towards_deg: { uniform: [0, 360] }
