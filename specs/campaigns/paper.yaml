# The paper's conditions (Persson & Wahlberg): boat up to 5 m/s, wind up to 10 m/s with gusts,
# heave up to 0.8 m, the 75 ms link with up to 10 % drops; the plant is not the model: every
# Table 1 parameter of the drone and the boat's yaw dynamics within ±15 % of the model's, both
# drags within ±30 %, and the effects the model leaves out (quadratic drag, a thrust lag, ground
# effect, vertical gusts, a current), as `Envelope::paper_with_model_error` draws them.
# Computation counts: each step's commands take effect 20 ms after the state they were computed
# from (about the longest step solve measured on the 2-core development machine).
#
#   cargo run --release -p landing-sim -- campaign specs/campaigns/paper.yaml --out-dir out/paper
name: paper
description: paper envelope, plant ±15 % (drag ±30 %) with unmodelled effects, 20 ms compute delay
base: ../scenarios/moving_boat.yaml
count: 1000
seed: 2024
set:
  duration_s: 60
  compute: { delay: fixed, fixed_ms: 20 }
  plant.drone.vertical_drag: 0.3
vary:
  # the boat cruises east; the wind and the current blow from any direction (only their
  # directions relative to the boat matter)
  boat.speed: { uniform: [0, 5] }
  # the drone starts 15-30 m behind, up to 8 m to a side, 6-10 m up, moving with the boat
  drone.x: { uniform: [-30, -15] }
  drone.y: { uniform: [-8, 8] }
  drone.z: { uniform: [6, 10] }
  drone.vx: { same_as: boat.speed }
  wind.speed: { uniform: [0, 10] }
  wind.towards_deg: { uniform: [0, 360] }
  wind.gust_sigma: { uniform: [0, 1] }
  wind.vertical_gust_sigma: { uniform: [0, 0.5] }
  waves.amplitude_m: { uniform: [0, 0.8] }
  waves.period_s: { uniform: [6, 12] }
  waves.phase_deg: { uniform: [0, 360] }
  link.drop_probability: { uniform: [0, 0.1] }
  # the plant: Table 1 within ±15 %, drag within ±30 %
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
  # what the model leaves out
  plant.drone.drag_quadratic: { uniform: [0, 0.02] }
  plant.drone.thrust_lag_s: { uniform: [0, 0.08] }
  plant.drone.ground_effect_rotor_radius_m: { uniform: [0, 0.2] }
  plant.boat.current_speed: { uniform: [0, 0.5] }
  plant.boat.current_towards_deg: { uniform: [0, 360] }
