# Truck and trailer (kinematic, hitch angle), reversing along a line, nonlinear, N = 40, hard hitch-angle path row.
name: trailer
parameters:
  L1: { value: 3.5 }
  L2: { value: 6.0 }
models:
  rig:
    states:
      px: {}
      py: { lower: -3, upper: 3, soft: { l1: 100 } }
      th1: {}
      th2: {}
    inputs:
      v: { lower: -2, upper: 0 }
      delta: { lower: -0.6, upper: 0.6 }
    dynamics:
      continuous:
        px: "v * cos(th2) * cos(th1 - th2)"
        py: "v * sin(th2) * cos(th1 - th2)"
        th1: "v * tan(delta) / L1"
        th2: "v * sin(th1 - th2) / L2"
problems:
  reverse:
    kind: nonlinear
    models: [rig]
    dt: 0.2
    horizon: 40
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { residual: [py, th2, v, delta], reference: [0, 0, -1, 0], weight: [1, 1, 0.1, 1] }
    constraints:
      path:
        - { name: jackknife, expr: "th1 - th2", lower: -0.8, upper: 0.8 }
