# Wind turbine above rated wind (5-MW class, one-mass drive train): aerodynamic torque
# k * v^3 * Cp(lambda, beta) / omega with a smooth power coefficient, first-order pitch
# actuator, generator torque and pitch command as inputs (torque bounds exclude zero), wind speed
# and power reference online, soft pitch-rate and power path constraints, RK4 x 2, N = 40.
name: wind_turbine
description: Rotor-speed and power regulation of a wind turbine by blade pitch and generator torque.
parameters:
  rho: { value: 1.225, unit: kg/m^3 }
  R_rot: { value: 63, unit: m, description: rotor radius }
  k_aero: { value: "0.5 * rho * pi * R_rot^2 / 1e6", unit: MW s^3/m^3, description: 0.5 rho A in MW per (m/s)^3 }
  J_rot: { value: 40, unit: 1e6 kg m^2, description: rotor and generator inertia on the low-speed shaft }
  cp_max: { value: 0.48 }
  lam_opt: { value: 8.1, description: tip-speed ratio of cp_max }
  lam_width: { value: 6.0, description: tip-speed-ratio distance at which Cp(0 pitch) falls to zero }
  beta_decay: { value: 10, unit: deg, description: pitch that divides Cp by e }
  tau_pitch: { value: 0.5, unit: s, description: pitch actuator time constant }
  pitch_rate_max: { value: 8, unit: deg/s }
  P_max: { value: 5.5, unit: MW }
models:
  turbine:
    states:
      om: { lower: 0.8, upper: 1.5, soft: { l1: 100 }, unit: rad/s, description: rotor speed }
      beta: { lower: 0, upper: 25, soft: { l1: 10 }, unit: deg, description: blade pitch }
    inputs:
      beta_cmd: { lower: 0, upper: 25, unit: deg }
      T_g: { lower: 0.5, upper: 4.5, unit: MN m, description: generator torque on the low-speed shaft }
    online:
      vw: { lower: 8, upper: 20, default: 14, unit: m/s, description: effective wind speed }
    dynamics:
      continuous:
        om: "(k_aero * vw^3 * cp_max * (1 - ((R_rot * om / vw - lam_opt) / lam_width)^2) * exp(-beta / beta_decay) / om - T_g) / J_rot"
        beta: "(beta_cmd - beta) / tau_pitch"
problems:
  above_rated:
    kind: nonlinear
    models: [turbine]
    dt: 0.2
    horizon: 40
    integrator: { rk4: { substeps: 2 } }
    online:
      om_ref: { lower: 0.8, upper: 1.3, default: 1.267, unit: rad/s }
      P_ref: { lower: 1, upper: 5, default: 5, unit: MW }
    cost:
      stage:
        - { name: speed, residual: "om / 0.05", reference: "om_ref / 0.05", weight: 1 }
        - { name: power, residual: "T_g * om / 0.5", reference: "P_ref / 0.5", weight: 1 }
        - { name: actuators, residual: ["beta_cmd / 25", "T_g / 4.5"], weight: [0.01, 0.01] }
      terminal:
        - { name: speed, residual: "om / 0.05", reference: "om_ref / 0.05", weight: 10 }
    constraints:
      path:
        - { name: pitch_rate, expr: "(beta_cmd - beta) / tau_pitch", lower: "-pitch_rate_max", upper: pitch_rate_max, soft: { l1: 10, l2: 1 } }
        - { name: power_limit, expr: "T_g * om", upper: P_max, soft: { l1: 100 } }
    solver:
      max_iterations: 40
      levenberg_marquardt: 1e-6
