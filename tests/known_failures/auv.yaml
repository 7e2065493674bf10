# Autonomous underwater vehicle in the horizontal plane (Fossen 3-DOF: surge, sway, yaw) with
# added-mass Coriolis coupling and quadratic drag |v|*v, underactuated (surge force and yaw
# moment only), line following with online speed reference, L2-soft sway bound, RK4 x 2, N = 30.
name: auv
description: Torpedo-shaped AUV following the x axis at an online surge speed.
parameters:
  m11: { value: 25.8, unit: kg, description: mass plus surge added mass }
  m22: { value: 33.8, unit: kg, description: mass plus sway added mass }
  m33: { value: 2.76, unit: kg m^2, description: yaw inertia plus added inertia }
  Xu: { value: 0.72 }
  Xuu: { value: 1.33 }
  Yv: { value: 0.89 }
  Yvv: { value: 36.5 }
  Nr: { value: 1.9 }
  Nrr: { value: 0.75 }
models:
  vehicle:
    states:
      px: { unit: m }
      py: { lower: -5, upper: 5, soft: { l1: 100 }, unit: m, description: cross-track position }
      psi: { unit: rad }
      su: { lower: -0.5, upper: 2.5, soft: { l1: 100 }, unit: m/s, description: surge velocity }
      sv: { lower: -0.5, upper: 0.5, soft: { l2: 500 }, unit: m/s, description: sway velocity }
      r: { lower: -1, upper: 1, soft: { l1: 100 }, unit: rad/s, description: yaw rate }
    inputs:
      tau_u: { lower: -10, upper: 30, unit: N }
      tau_r: { lower: -4, upper: 4, unit: N m }
    dynamics:
      continuous:
        px: "su * cos(psi) - sv * sin(psi)"
        py: "su * sin(psi) + sv * cos(psi)"
        psi: r
        su: "(tau_u + m22 * sv * r - Xu * su - Xuu * abs(su) * su) / m11"
        sv: "(-m11 * su * r - Yv * sv - Yvv * abs(sv) * sv) / m22"
        r: "(tau_r + (m11 - m22) * su * sv - Nr * r - Nrr * abs(r) * r) / m33"
problems:
  line_follow:
    kind: nonlinear
    models: [vehicle]
    dt: 0.2
    horizon: 30
    integrator: { rk4: { substeps: 2 } }
    online:
      u_ref: { lower: 0.3, upper: 2, default: 1.2, unit: m/s }
    cost:
      stage:
        - { name: cross_track, residual: [py, "sin(psi)", "1 - cos(psi)"], weight: [1, 2, 2] }
        - { name: speed, residual: su, reference: u_ref, weight: 2 }
        - { name: rates, residual: [sv, r], weight: [1, 0.5] }
        - { name: effort, residual: ["tau_u / 30", "tau_r / 4"], weight: 0.1 }
      terminal:
        - { name: cross_track, residual: [py, "sin(psi)", su], reference: [0, 0, u_ref], weight: [10, 20, 10] }
    solver:
      max_iterations: 40
      qp_max_iterations: 80
