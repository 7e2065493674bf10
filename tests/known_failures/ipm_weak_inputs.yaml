# Six inputs on two states, weights 0.01: the interior point's inputs 2–5e-6 from Clarabel's (polished).
name: many_inputs
models:
  plant:
    states:
      a: { lower: -1, upper: 1 }
      b: {}
    inputs:
      u1: { lower: -1, upper: 1 }
      u2: { lower: -1, upper: 1 }
      u3: { lower: 0, upper: 2 }
      u4: { lower: -0.3, upper: 0.3 }
      u5: { lower: -1, upper: 1 }
      u6: { lower: -1, upper: 1 }
    dynamics:
      discrete:
        a: "0.9 * a + 0.1 * u1 - 0.05 * u2 + 0.02 * u3"
        b: "b + 0.1 * a + 0.1 * u4 + 0.03 * u5 - 0.03 * u6"
problems:
  alloc:
    kind: linear
    models: [plant]
    dt: 0.1
    horizon: 5
    online:
      b_ref: { lower: -3, upper: 3, default: 1 }
    cost:
      stage:
        - { residual: b, reference: b_ref, weight: 10 }
        - { residual: [u1, u2, u3, u4, u5, u6], weight: 0.01 }
    constraints:
      path:
        - { name: budget, expr: "u1 + u2 + u3 + u5 + u6", upper: 2.5 }
    solver: { method: auto, condensing: full }
