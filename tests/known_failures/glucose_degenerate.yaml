# Bergman glucose-insulin model: a degenerate last input (no terminal cost) that the golden reference misses at an objective of 2.5e5, and an unbounded state of natural size 1e-3 drawn at +-10 by the robust test.
name: glucose
parameters:
  p1: { value: 0.028 }
  p2: { value: 0.025 }
  p3: { value: 1.3e-5 }
  n: { value: 0.09 }
  Gb: { value: 80 }
  Ib: { value: 7 }
  V: { value: 12 }
models:
  patient:
    states:
      G: { lower: 40, upper: 400, soft: { l1: 10, l2: 0.1 }, unit: mg/dL }
      X: {}
      I: { lower: 0 }
    inputs:
      u: { lower: 0, upper: 50, unit: mU/min }
    online:
      meal: { lower: 0, upper: 10, default: 0 }
    dynamics:
      continuous:
        G: "-p1 * (G - Gb) - X * G + meal"
        X: "-p2 * X + p3 * (I - Ib)"
        I: "-n * I + u / V"
problems:
  dose:
    kind: nonlinear
    models: [patient]
    dt: 5
    horizon: 36
    integrator: { rk4: { substeps: 5 } }
    cost:
      stage:
        - { residual: [G, u], reference: [110, 0], weight: [1, 0.01] }
