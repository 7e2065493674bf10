# Fast and slow modes (time constants 0.01 s and 10 s) with RK4 at 10 substeps; nonlinear saturation atan in the input path.
name: stiff
models:
  plant:
    states:
      fast: {}
      slow: { lower: -5, upper: 5, soft: { l1: 100, l2: 10 } }
    inputs:
      u: { lower: -2, upper: 2 }
    dynamics:
      continuous:
        fast: "(atan(u) - fast) / 0.01"
        slow: "(fast - 0.1 * slow) / 10"
problems:
  drive:
    kind: nonlinear
    models: [plant]
    dt: 0.1
    horizon: 30
    integrator: { rk4: { substeps: 10 } }
    online:
      s_ref: { lower: -3, upper: 3, default: 2 }
    cost:
      stage:
        - { residual: [slow, u], reference: [s_ref, 0], weight: [1, 0.01] }
      terminal:
        - { residual: slow, reference: s_ref, weight: 100 }
