# A double integrator at N = 300 (1 800 rows): Clarabel ends Other on 2 of 100 golden instances.
name: long_horizon
models:
  mass:
    states:
      p: { lower: -10, upper: 10 }
      v: { lower: -1, upper: 1 }
    inputs:
      a: { lower: -0.5, upper: 0.5 }
    online:
      p_ref: { lower: -5, upper: 5, default: 3 }
    dynamics:
      continuous: { p: v, v: a }
problems:
  slow:
    kind: linear
    models: [mass]
    dt: 0.01
    horizon: 300
    cost:
      stage:
        - { residual: p, reference: p_ref, weight: 1 }
        - { residual: a, weight: 0.001 }
      terminal:
        - { residual: [p, v], reference: [p_ref, 0], weight: 100 }
    solver: { condensing: none }
