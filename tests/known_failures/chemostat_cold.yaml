# (known failure) Chemostat with Monod growth (division by the substrate), dilution rate input, nonlinear, soft positivity.
name: chemostat
parameters:
  mu_max: { value: 0.5 }
  Ks: { value: 0.2 }
  Y: { value: 0.5 }
  Sf: { value: 10 }
models:
  tank:
    states:
      X: { lower: 0, upper: 20, soft: { l1: 100 } }
      S: { lower: 0, upper: 10, soft: { l1: 100 } }
    inputs:
      D: { lower: 0, upper: 0.45 }
    online:
      X_ref: { lower: 1, upper: 5, default: 4 }
    dynamics:
      continuous:
        X: "mu_max * S / (Ks + S) * X - D * X"
        S: "-mu_max * S / (Ks + S) * X / Y + D * (Sf - S)"
problems:
  produce:
    kind: nonlinear
    models: [tank]
    dt: 0.5
    horizon: 30
    integrator: { rk4: { substeps: 2 } }
    cost:
      stage:
        - { residual: [X, D], reference: [X_ref, 0.2], weight: [1, 1] }
