# (known failure) Double pendulum on a cart (simplified point masses), nonlinear, N = 40, one force input.
name: dpc
parameters:
  g: { value: 9.81 }
models:
  rig:
    states:
      p: { lower: -1.5, upper: 1.5, soft: { l1: 500 } }
      a1: {}
      a2: {}
      v: {}
      w1: {}
      w2: {}
    inputs:
      f: { lower: -20, upper: 20 }
    dynamics:
      continuous:
        p: v
        a1: w1
        a2: w2
        v: f
        w1: "g * sin(a1) - f * cos(a1) - 0.5 * g * sin(a2 - a1)"
        w2: "g * sin(a2) - f * cos(a2) + 0.5 * g * sin(a2 - a1) - 0.1 * w2"
problems:
  balance:
    kind: nonlinear
    models: [rig]
    dt: 0.02
    horizon: 40
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { residual: [p, a1, a2, v, w1, w2, f], weight: [1, 50, 50, 0.1, 1, 1, 0.001] }
      terminal:
        - { residual: [p, a1, a2, v, w1, w2], weight: [10, 500, 500, 1, 10, 10] }
