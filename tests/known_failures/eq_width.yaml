# A double integrator steered to rest at the origin by a hard terminal equality (lower = upper),
# the textbook stabilising MPC, in the three QP methods; and an equality path constraint.
name: eq_width
models:
  di:
    states: { p: {}, v: { lower: -2, upper: 2, soft: { l1: 100 } } }
    inputs: { a: { lower: -1, upper: 1 } }
    dynamics:
      discrete: { p: "p + 0.1 * v + 0.005 * a", v: "v + 0.1 * a" }
  di2:
    states: { p: {}, v: {} }
    inputs: { a: { lower: -1, upper: 1 }, b: { lower: -1, upper: 1 } }
    dynamics:
      continuous: { p: "v", v: "a + b" }
problems:
  split:
    kind: nonlinear
    models: [di2]
    dt: 0.1
    horizon: 10
    cost:
      stage: [{ residual: [p, v, a, b], weight: [1, 0.1, 0.1, 0.1] }]
    constraints:
      path:
        - { name: balanced, expr: "a - b", lower: -1e-6, upper: 1e-6 }

