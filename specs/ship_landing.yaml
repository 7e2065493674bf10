# yaml-language-server: $schema=../docs/spec.schema.json
# Cooperative landing of a quadcopter on a moving boat:
# L. Persson and B. Wahlberg, "Model Predictive Control for Autonomous Ship Landing in a
# Search and Rescue Scenario" (KTH). Equation and table numbers refer to that paper; values the
# paper leaves out come from shared/notes/landing-problem.md.
name: ship_landing
description: |
  Cooperative ship landing (Persson & Wahlberg): a nonlinear horizontal MPC that plans the drone
  and the boat together (Eq. 14) and a linear vertical MPC with the big-M safety region (Eq. 10-11)
  and the touchdown-velocity constraint (Section III.D).

parameters:
  # Gravity and drag.
  g: { value: 9.81, unit: m/s^2, description: gravitational acceleration g }
  D: { value: [[0.1, 0.0], [0.0, 0.1]], unit: 1/s, description: linear horizontal drag D of the drone (Eq. 7) }
  D_b: { value: [[0.1, 0.0], [0.0, 0.1]], unit: 1/s, description: linear drag D_b of the boat (Eq. 9) }
  # Table 1: attitude and vertical responses of the drone (Eq. 2-6).
  k_phi: { value: 0.95, description: roll gain k_φ (Table 1) }
  omega_phi: { value: 9.0, unit: rad/s, description: roll natural frequency ω_φ (Table 1) }
  xi_phi: { value: 0.72, description: roll damping ξ_φ (Table 1) }
  k_theta: { value: 1.02, description: pitch gain k_θ (Table 1) }
  omega_theta: { value: 11.0, unit: rad/s, description: pitch natural frequency ω_θ (Table 1) }
  xi_theta: { value: 0.7, description: pitch damping ξ_θ (Table 1) }
  k_psi: { value: 1.0, description: yaw-rate gain k_ψ (Table 1) }
  tau_psi: { value: 0.1, unit: s, description: yaw-rate time constant τ_ψ (Table 1) }
  k_w: { value: 1.0, description: vertical-velocity gain k_w (Table 1) }
  tau_w: { value: 0.4, unit: s, description: vertical-velocity time constant τ_w (Table 1) }
  # Table 2: platform limits of the DJI Matrice 100.
  tilt_max: { value: "35 * pi / 180", unit: rad, description: "maximum tilt |φ|, |θ| (35°, Table 2)" }
  psi_dot_max: { value: "150 * pi / 180", unit: rad/s, description: "maximum yaw rate ψ̇ (150°/s, Table 2)" }
  v_max: { value: 22.0, unit: m/s, description: maximum horizontal speed (Table 2) }
  w_cmd_min: { value: -4.0, unit: m/s, description: fastest commanded descent (Table 2) }
  w_cmd_max: { value: 5.0, unit: m/s, description: fastest commanded ascent (Table 2) }
  # Boat (CB90 class, Eq. 9).
  k_b: { value: 1.0, description: boat yaw-rate gain }
  tau_b: { value: 1.5, unit: s, description: boat yaw-rate time constant }
  T_b_min: { value: -2.0, unit: m/s^2, description: strongest braking thrust acceleration T_b }
  T_b_max: { value: 2.5, unit: m/s^2, description: strongest forward thrust acceleration T_b }
  psi_dot_b_max: { value: 0.3, unit: rad/s, description: "boat yaw-rate command limit ψ̇_cmd,b" }
  # Safety region (Eq. 10-11) and touchdown velocity (Section III.D).
  d_land: { value: 0.5, unit: m, description: horizontal distance d_land where the cone meets the deck }
  d_safe: { value: 2.0, unit: m, description: horizontal distance d_safe where the cone reaches h_safe }
  h_safe: { value: 2.5, unit: m, description: safe height h_safe above the deck outside the landing set }
  big_M: { value: 100.0, description: big-M constant M of Eq. 10 }
  A_safe:
    value: [[0.0, 1.0], ["-h_safe", "d_safe - d_land"]]
    description: region matrix A of Eq. 10 acting on [d; Δh]
  k_safe:
    value: ["h_safe", "-h_safe * d_land"]
    description: region vector k of Eq. 10
  w_min: { value: -3.0, unit: m/s, description: lowest relative vertical velocity w_min }
  k_1: { value: -0.5, unit: 1/s, description: slope k₁ of the altitude-dependent sink-rate limit }
  w_min_land: { value: 0.5, unit: m/s, description: "sink rate w_min,land allowed at the deck" }
  # Cost weights (landing-problem.md).
  q_along: { value: 5.0, description: weight of the along-track relative position }
  q_cross: { value: 1.0, description: weight of the cross-track relative position }
  q_vel: { value: 2.0, description: weight of the relative horizontal velocity }
  r_drone: { value: 5.0, description: weight of the drone's horizontal inputs }
  r_boat: { value: 1.0, description: weight of the boat's inputs }
  q_mission: { value: 0.5, description: weight of the boat's deviation from its reference velocity }
  terminal_factor: { value: 10.0, description: terminal weights are the stage weights times this }
  slack: { value: 500.0, description: L1 slack weight of the softened safety constraints }

models:
  drone:
    description: Horizontal dynamics of the quadcopter (Eq. 7-8 with ẇ = 0, Section V.B split).
    states:
      x: { unit: m, description: east position }
      y: { unit: m, description: north position }
      vx: { unit: m/s, description: east velocity }
      vy: { unit: m/s, description: north velocity }
      phi: { lower: "-tilt_max", upper: tilt_max, unit: rad, description: roll φ }
      phi_dot: { unit: rad/s, description: roll rate φ̇ }
      theta: { lower: "-tilt_max", upper: tilt_max, unit: rad, description: pitch θ }
      theta_dot: { unit: rad/s, description: pitch rate θ̇ }
      psi: { unit: rad, description: "yaw ψ, from east, counter-clockwise" }
      psi_dot: { lower: "-psi_dot_max", upper: psi_dot_max, unit: rad/s, description: yaw rate ψ̇ }
    inputs:
      phi_cmd: { lower: "-tilt_max", upper: tilt_max, unit: rad, description: roll command φ_cmd }
      theta_cmd: { lower: "-tilt_max", upper: tilt_max, unit: rad, description: pitch command θ_cmd }
      psi_dot_cmd: { lower: "-psi_dot_max", upper: psi_dot_max, unit: rad/s, description: yaw-rate command ψ̇_cmd }
    online:
      a_x: { unit: m/s^2, lower: -5, upper: 5, description: "estimated external acceleration a_ext,x (wind)" }
      a_y: { unit: m/s^2, lower: -5, upper: 5, description: "estimated external acceleration a_ext,y (wind)" }
    dynamics:
      continuous:
        x: vx
        y: vy
        vx: "g * (cos(psi) * tan(theta) + sin(psi) * tan(phi) / cos(theta)) - D[0, 0] * vx + a_x"
        vy: "g * (sin(psi) * tan(theta) - cos(psi) * tan(phi) / cos(theta)) - D[1, 1] * vy + a_y"
        phi: phi_dot
        phi_dot: "k_phi * omega_phi^2 * phi_cmd - 2 * xi_phi * omega_phi * phi_dot - omega_phi^2 * phi"
        theta: theta_dot
        theta_dot: "k_theta * omega_theta^2 * theta_cmd - 2 * xi_theta * omega_theta * theta_dot - omega_theta^2 * theta"
        psi: psi_dot
        psi_dot: "(k_psi * psi_dot_cmd - psi_dot) / tau_psi"

  boat:
    description: The boat's horizontal dynamics (Eq. 9); its heave is estimated separately.
    states:
      x_b: { unit: m, description: boat east position }
      y_b: { unit: m, description: boat north position }
      vx_b: { unit: m/s, description: boat east velocity }
      vy_b: { unit: m/s, description: boat north velocity }
      psi_b: { unit: rad, description: boat heading ψ_b }
      psi_dot_b: { unit: rad/s, description: boat yaw rate ψ̇_b }
    inputs:
      T_b: { lower: T_b_min, upper: T_b_max, unit: m/s^2, description: forward thrust acceleration T_b }
      psi_dot_cmd_b: { lower: "-psi_dot_b_max", upper: psi_dot_b_max, unit: rad/s, description: "yaw-rate command ψ̇_cmd,b" }
    online:
      a_bx: { unit: m/s^2, lower: -1, upper: 1, description: "estimated drift acceleration of the boat, east" }
      a_by: { unit: m/s^2, lower: -1, upper: 1, description: "estimated drift acceleration of the boat, north" }
    dynamics:
      continuous:
        x_b: vx_b
        y_b: vy_b
        vx_b: "cos(psi_b) * T_b - D_b[0, 0] * vx_b + a_bx"
        vy_b: "sin(psi_b) * T_b - D_b[1, 1] * vy_b + a_by"
        psi_b: psi_dot_b
        psi_dot_b: "(k_b * psi_dot_cmd_b - psi_dot_b) / tau_b"

  drone_vertical:
    description: Vertical dynamics of the quadcopter (Eq. 2), first order in w.
    states:
      z: { unit: m, description: altitude }
      w: { unit: m/s, description: "vertical velocity w, positive up" }
    inputs:
      w_cmd: { lower: w_cmd_min, upper: w_cmd_max, unit: m/s, description: vertical velocity command w_cmd }
    online:
      a_z: { unit: m/s^2, lower: -5, upper: 5, description: "estimated external vertical acceleration a_ext,z (model error, gusts): offset-free vertical MPC" }
    dynamics:
      continuous:
        z: w
        w: "(k_w * w_cmd - w) / tau_w + a_z"

problems:
  horizontal:
    description: Cooperative horizontal MPC over the drone and the boat (Eq. 14).
    kind: nonlinear
    models: [drone, boat]
    dt: 0.1
    horizon: 40
    integrator: { rk4: { substeps: 2 } }
    online:
      v_ref_b: { unit: m/s, lower: 0, upper: 10, description: the boat's mission speed }
      psi_ref_b: { unit: rad, lower: -3.14, upper: 3.14, description: the boat's mission heading }
    cost:
      stage:
        - name: relative_position
          residual:
            - "cos(psi_b) * (x - x_b) + sin(psi_b) * (y - y_b)"
            - "-sin(psi_b) * (x - x_b) + cos(psi_b) * (y - y_b)"
          weight: [q_along, q_cross]
        - { name: relative_velocity, residual: ["vx - vx_b", "vy - vy_b"], weight: q_vel }
        - { name: drone_inputs, residual: [phi_cmd, theta_cmd, psi_dot_cmd], weight: r_drone }
        - { name: boat_inputs, residual: [T_b, psi_dot_cmd_b], weight: r_boat }
        - name: boat_mission
          residual: [vx_b, vy_b]
          reference: ["v_ref_b * cos(psi_ref_b)", "v_ref_b * sin(psi_ref_b)"]
          weight: q_mission
      terminal:
        - name: relative_position
          residual:
            - "cos(psi_b) * (x - x_b) + sin(psi_b) * (y - y_b)"
            - "-sin(psi_b) * (x - x_b) + cos(psi_b) * (y - y_b)"
          weight: ["terminal_factor * q_along", "terminal_factor * q_cross"]
        - { name: relative_velocity, residual: ["vx - vx_b", "vy - vy_b"], weight: "terminal_factor * q_vel" }
    constraints:
      path:
        - { name: horizontal_speed, expr: "vx^2 + vy^2", upper: "v_max^2" }
    solver:
      max_iterations: 50
      qp_max_iterations: 100
      tolerance: 1e-8
      warm_start: true
      condensing: none  # Riccati recursion: faster than the condensed Cholesky at N = 40 (see benches/)
      # A measured state beyond the tilt, yaw-rate or speed limits (a gust, an estimate) can
      # leave the QP infeasible: then solve it again with those rows as an exact L1 penalty,
      # for the least-violation command. Feasible QPs keep the limits hard.
      relax_state_rows: { l1: 1000 }

  vertical:
    description: Linear vertical MPC with the safety region and the touchdown constraint (Section V.B).
    kind: linear
    models: [drone_vertical]
    dt: 0.1
    horizon: 40
    integrator: zoh
    online:
      h_deck: { unit: m, lower: -1, upper: 1, description: predicted deck height at the stage (heave estimator) }
      w_deck: { unit: m/s, lower: -1, upper: 1, description: predicted deck vertical rate at the stage }
      d: { unit: m, lower: 0, upper: 30, description: predicted horizontal drone-boat distance d(i) (horizontal plan) }
      b1: { lower: 0, upper: 1, description: "binary b₁(i), 1 inside the landing set (leaves the cone)" }
      b2: { lower: 0, upper: 1, description: "binary b₂(i), 1 outside it (leaves the floor)" }
      h_margin: { unit: m, lower: 0, upper: 2, description: "back-off of the planned height from the safety region (constraint tightening)" }
      w_margin: { unit: m/s, lower: 0, upper: 2, description: "back-off of the planned relative vertical velocity from the touchdown limit (constraint tightening)" }
    cost:
      stage:
        - { name: height_over_deck, residual: "b1 * (z - h_deck)", weight: 1.0 }
        - { name: relative_velocity, residual: "w - w_deck", weight: 0.5 }
        - { name: input, residual: w_cmd, weight: 1.0 }
      terminal:
        - { name: height_over_deck, residual: "b1 * (z - h_deck)", weight: "terminal_factor * 1.0" }
        - { name: relative_velocity, residual: "w - w_deck", weight: "terminal_factor * 0.5" }
    constraints:
      regions:
        - name: safety
          coordinates: [d, "z - h_deck - h_margin"]
          A: A_safe
          k: k_safe
          M: big_M
          binaries: [b1, b2]
          max_active: 1
          soft: { l1: slack }
      touchdown:
        height: "z - h_deck"
        velocity: "w - w_deck - w_margin"
        w_min: w_min
        k1: k_1
        w_min_land: w_min_land
        soft: { l1: slack }
    solver:
      max_iterations: 30
      tolerance: 1e-8
      warm_start: true
      condensing: none  # Riccati recursion: faster than the condensed Cholesky at N = 40 (see benches/)
