# (known failure) Two-product inventory with a shared capacity, discrete linear, N = 12, backlog soft, method auto.
name: inventory
models:
  store:
    states:
      s1: { lower: 0, upper: 100, soft: { l1: 10 } }
      s2: { lower: 0, upper: 100, soft: { l1: 10 } }
    inputs:
      o1: { lower: 0, upper: 40 }
      o2: { lower: 0, upper: 40 }
    online:
      d1: { lower: 0, upper: 30, default: 10 }
      d2: { lower: 0, upper: 30, default: 15 }
    dynamics:
      discrete:
        s1: "s1 + o1 - d1"
        s2: "s2 + o2 - d2"
problems:
  plan:
    kind: linear
    models: [store]
    dt: 1
    horizon: 12
    cost:
      stage:
        - { residual: [s1, s2], reference: [20, 20], weight: 0.1 }
        - { residual: [o1, o2], weight: 0.01 }
    constraints:
      path:
        - { name: capacity, expr: "o1 + o2", upper: 50 }
        - { name: storage, expr: "s1 + s2", upper: 150, soft: { l1: 5 } }
