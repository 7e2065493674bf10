# Repro: the dual active set ends Ok(MaxIterations) on QPs Clarabel finds primal infeasible
# (hard velocity bounds the bounded forces cannot keep); generated golden tests
# random_instances_agree_with_clarabel (instances 1, 28, 67, 72, 74) and
# warm_started_sequence_agrees_with_clarabel (step 0) fail for method ActiveSet only.
# A chain of three masses joined by springs, forces on the first and the last, continuous
# dynamics discretised by zoh; three problems differing in the QP method.
name: as_infeasible_cap
parameters:
  k: { value: 2.0, unit: N/m }
  c: { value: 0.1, unit: N s/m }
  m: { value: 1.0, unit: kg }
  Q: { value: [[4, 0, 0], [0, 4, 0], [0, 0, 4]] }
  F_max: { value: 0.5 }
models:
  chain:
    states:
      x1: { lower: -4, upper: 4, soft: { l1: 1000, l2: 100 } }
      x2: { lower: -4, upper: 4, soft: { l1: 1000, l2: 100 } }
      x3: { lower: -4, upper: 4, soft: { l1: 1000, l2: 100 } }
      v1: { lower: -1, upper: 1 }
      v2: { lower: -1, upper: 1 }
      v3: { lower: -1, upper: 1 }
    inputs:
      f1: { lower: "-F_max", upper: F_max }
      f3: { lower: "-F_max", upper: F_max }
    dynamics:
      continuous:
        x1: v1
        x2: v2
        x3: v3
        v1: "(f1 - k * x1 + k * (x2 - x1) - c * v1) / m"
        v2: "(-k * (x2 - x1) + k * (x3 - x2) - c * v2) / m"
        v3: "(f3 - k * (x3 - x2) - c * v3) / m"
problems:
  chain_as:
    kind: linear
    models: [chain]
    dt: 0.1
    horizon: 25
    integrator: zoh
    cost:
      stage:
        - { name: pos, residual: [x1, x2, x3], weight: Q }
        - { name: vel, residual: [v1, v2, v3], weight: 0.1 }
        - { name: effort, residual: [f1, f3], weight: [0.5, 0.5] }
      terminal:
        - { residual: [x1, x2, x3], weight: 40 }
    constraints:
      terminal:
        - { name: settled, expr: "x1 + x2 + x3", lower: -0.5, upper: 0.5, soft: { l1: 100 } }
    solver:
      method: active_set
