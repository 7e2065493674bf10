# Repro: golden random_instances_agree_with_clarabel of problem `comfort` fails on 2 of 100
# instances, both the interior point's: instance 95 (cold) ends MaxIterations, instance 9 (hot)
# NumericalFailure (the active set answers). The 82 input disagreements of about 1e-5 this spec
# was first kept for were Clarabel's (the reference is polished on its active set now).
# A discrete two-zone thermal model: online parameters in references and in bounds (a comfort
# band and a power cap), matrix-valued weights from parameters, condensing on.
name: th_a
parameters:
  a: { value: [[0.9, 0.05], [0.04, 0.92]] }
  b: { value: [0.08, 0.06] }
  Wz: { value: [[2.0, 0.5], [0.5, 1.0]] }
  Ru: { value: [[0.1, 0.02], [0.02, 0.1]] }
models:
  building:
    states:
      t1: { unit: degC }
      t2: { unit: degC }
    inputs:
      p1: { lower: 0, upper: 5 }
      p2: { lower: 0, upper: 5 }
    online:
      t_out: { lower: -20, upper: 40, default: 5 }
      p_max: { lower: 0.5, upper: 10, default: 5 }
      t_lo: { lower: 10, upper: 25, default: 19 }
      t_hi: { lower: 15, upper: 30, default: 24 }
      t_set: { lower: 10, upper: 30, default: 21 }
    dynamics:
      discrete:
        t1: "a[0, 0] * t1 + a[0, 1] * t2 + b[0] * p1 + (1 - a[0, 0] - a[0, 1]) * t_out"
        t2: "a[1, 0] * t1 + a[1, 1] * t2 + b[1] * p2 + (1 - a[1, 0] - a[1, 1]) * t_out"
problems:
  comfort:
    kind: linear
    models: [building]
    dt: 900
    horizon: 12
    cost:
      stage:
        - { name: tracking, residual: [t1, t2], reference: [t_set, t_set], weight: Wz }
        - { name: energy, residual: [p1, p2], weight: Ru }
    constraints:
      bounds:
        t1: { lower: t_lo, upper: t_hi, soft: { l1: 50, l2: 5 } }
        t2: { lower: t_lo, upper: t_hi, soft: { l1: 50, l2: 5 } }
      path:
        - { name: total_power, expr: "p1 + p2", upper: 7.5 }
    solver:
      condensing: full
      tolerance: 1e-9
