# Planar quadrotor (y, z, theta), two rotor thrusts, nonlinear, N = 30, RK4 2 substeps.
name: planar_quad
parameters:
  m: { value: 0.5 }
  I: { value: 0.01 }
  arm: { value: 0.15 }
  g: { value: 9.81 }
models:
  pq:
    states:
      y: {}
      z: { lower: 0, upper: 10, soft: { l1: 1000 } }
      theta: { lower: -1, upper: 1 }
      vy: {}
      vz: {}
      omega: {}
    inputs:
      f1: { lower: 0, upper: 6 }
      f2: { lower: 0, upper: 6 }
    online:
      y_ref: { lower: -5, upper: 5, default: 1 }
      z_ref: { lower: 0.5, upper: 8, default: 2 }
    dynamics:
      continuous:
        y: vy
        z: vz
        theta: omega
        vy: "-(f1 + f2) * sin(theta) / m"
        vz: "(f1 + f2) * cos(theta) / m - g"
        omega: "arm * (f1 - f2) / I"
problems:
  fly:
    kind: nonlinear
    models: [pq]
    dt: 0.05
    horizon: 30
    integrator: { rk4: { substeps: 2 } }
    cost:
      stage:
        - { residual: ["y", z, theta, vy, vz, omega], reference: [y_ref, z_ref, 0, 0, 0, 0], weight: [10, 10, 1, 1, 1, 0.1] }
        - { residual: [f1, f2], reference: ["m * g / 2", "m * g / 2"], weight: 0.1 }
      terminal:
        - { residual: ["y", z, vy, vz], reference: [y_ref, z_ref, 0, 0], weight: 100 }
