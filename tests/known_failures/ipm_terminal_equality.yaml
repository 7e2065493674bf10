# Repro: with hard terminal equalities, random instance 72 of golden
# random_instances_agree_with_clarabel (interior point, cold) ends MaxIterations where Clarabel
# finds it primal infeasible (before equalities had a side of their own: NumericalFailure on
# instances 25 38 39 54 56 instead).
# A double integrator steered to rest at the origin by a hard terminal equality (lower = upper),
# the textbook stabilising MPC, in the three QP methods; and an equality path constraint.
name: ipm_terminal_equality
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
  to_rest_ipm:
    kind: linear
    models: [di]
    dt: 0.1
    horizon: 30
    cost:
      stage: [{ residual: [p, v, a], weight: [1, 0.1, 0.1] }]
    constraints:
      terminal:
        - { name: at_origin, expr: p, lower: 0, upper: 0 }
        - { name: at_rest, expr: v, lower: 0, upper: 0 }
    solver: { method: ipm }
