# A 12-state quadrotor with full attitude (small-angle-free Euler kinematics), thrust and three body rates, N = 20.
name: quad12
parameters:
  g: { value: 9.81 }
  m: { value: 1.2 }
models:
  body:
    states:
      px: {}
      py: {}
      pz: { lower: 0, upper: 50, soft: { l1: 1000 } }
      vx: {}
      vy: {}
      vz: {}
      roll: { lower: -0.7, upper: 0.7 }
      pitch: { lower: -0.7, upper: 0.7 }
      yaw: {}
      p: {}
      q: {}
      r: {}
    inputs:
      thrust: { lower: 2, upper: 25, unit: N }
      tx: { lower: -1, upper: 1 }
      ty: { lower: -1, upper: 1 }
      tz: { lower: -0.5, upper: 0.5 }
    online:
      z_ref: { lower: 1, upper: 20, default: 5 }
    dynamics:
      continuous:
        px: vx
        py: vy
        pz: vz
        vx: "thrust / m * (cos(roll) * sin(pitch) * cos(yaw) + sin(roll) * sin(yaw))"
        vy: "thrust / m * (cos(roll) * sin(pitch) * sin(yaw) - sin(roll) * cos(yaw))"
        vz: "thrust / m * cos(roll) * cos(pitch) - g"
        roll: "p + (q * sin(roll) + r * cos(roll)) * tan(pitch)"
        pitch: "q * cos(roll) - r * sin(roll)"
        yaw: "(q * sin(roll) + r * cos(roll)) / cos(pitch)"
        p: "10 * tx - 0.5 * p"
        q: "10 * ty - 0.5 * q"
        r: "5 * tz - 0.5 * r"
problems:
  hover:
    kind: nonlinear
    models: [body]
    dt: 0.05
    horizon: 20
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { residual: [px, py, pz, vx, vy, vz], reference: [0, 0, z_ref, 0, 0, 0], weight: [5, 5, 10, 1, 1, 1] }
        - { residual: [roll, pitch, yaw, p, q, r], weight: 0.5 }
        - { residual: [thrust, tx, ty, tz], reference: ["m * g", 0, 0, 0], weight: [0.01, 0.1, 0.1, 0.1] }
      terminal:
        - { residual: [px, py, pz, vx, vy, vz], reference: [0, 0, z_ref, 0, 0, 0], weight: 50 }
