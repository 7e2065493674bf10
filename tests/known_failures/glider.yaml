# Longitudinal point-mass dynamics of a sailplane (speed, flight-path angle, altitude, range)
# with a parabolic drag polar, lift coefficient as the input (bounds exclude zero), online
# speed-to-fly reference and vertical air mass velocity (thermal or sink), soft speed bounds
# (stall and never-exceed), soft load-factor path constraint, soft terminal flight-path
# constraint, RK4 x 2, N = 40.
name: glider
description: Sailplane holding an online speed-to-fly while damping the phugoid, lift coefficient as the control.
parameters:
  g: { value: 9.81 }
  mass: { value: 400, unit: kg }
  S_w: { value: 11.0, unit: m^2, description: wing area }
  rho: { value: 1.1, unit: kg/m^3 }
  CD0: { value: 0.012, description: zero-lift drag coefficient }
  k_ind: { value: 0.02, description: induced drag factor }
  n_max: { value: 3.5, description: largest load factor }
models:
  sailplane:
    states:
      V: { lower: 23, upper: 60, soft: { l1: 100 }, unit: m/s, description: airspeed }
      gam: { lower: -0.5, upper: 0.5, soft: { l1: 100 }, unit: rad, description: flight-path angle }
      h: { unit: m, description: altitude }
      xr: { unit: m, description: distance flown }
    inputs:
      CL: { lower: 0.15, upper: 1.3, description: lift coefficient }
    online:
      w_air: { lower: -3, upper: 5, default: 0, unit: m/s, description: vertical velocity of the air mass }
    dynamics:
      continuous:
        V: "-0.5 * rho * V^2 * S_w * (CD0 + k_ind * CL^2) / mass - g * sin(gam)"
        gam: "0.5 * rho * V * S_w * CL / mass - g * cos(gam) / V"
        h: "V * sin(gam) + w_air"
        xr: "V * cos(gam)"
problems:
  speed_to_fly:
    kind: nonlinear
    models: [sailplane]
    dt: 0.5
    horizon: 40
    integrator: { rk4: { substeps: 2 } }
    online:
      V_ref: { lower: 25, upper: 50, default: 30, unit: m/s }
    cost:
      stage:
        - { name: speed, residual: "V / 5", reference: "V_ref / 5", weight: 1 }
        - { name: phugoid, residual: "gam / 0.05", weight: 0.2 }
        - { name: lift, residual: "CL / 0.5", reference: "2 * mass * g / (rho * S_w * V_ref^2) / 0.5", weight: 0.1 }
      terminal:
        - { name: speed, residual: "V / 5", reference: "V_ref / 5", weight: 10 }
    constraints:
      path:
        - { name: load_factor, expr: "0.5 * rho * V^2 * S_w * CL / (mass * g)", lower: 0, upper: n_max, soft: { l1: 100 } }
      terminal:
        - { name: steady_glide, expr: gam, lower: -0.1, upper: 0.02, soft: { l1: 50 } }
    solver:
      max_iterations: 40
      levenberg_marquardt: 1e-6
