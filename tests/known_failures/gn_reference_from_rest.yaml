# A unicycle avoiding a circular obstacle given online (a nonlinear path constraint, soft l1+l2),
# following a reference point; problem-level online parameters.
name: uni_noobs
parameters:
  r_safe: { value: 0.6, unit: m }
  v_max: { value: 1.5 }
  w_max: { value: 2.0 }
models:
  robot:
    states:
      "x": {}
      "y": {}
      th: {}
    inputs:
      v: { lower: -0.5, upper: v_max }
      w: { lower: "-w_max", upper: w_max }
    dynamics:
      continuous:
        x: "v * cos(th)"
        "y": "v * sin(th)"
        th: w
problems:
  avoid:
    kind: nonlinear
    models: [robot]
    dt: 0.1
    horizon: 25
    integrator: { rk4: { substeps: 2 } }
    online:
      ox: { lower: -10, upper: 10, default: 2 }
      oy: { lower: -10, upper: 10, default: 0.05 }
      gx: { lower: -10, upper: 10, default: 4 }
      gy: { lower: -10, upper: 10, default: 0 }
    cost:
      stage:
        - { name: goal, residual: [x, "y"], reference: [gx, gy], weight: 1 }
        - { name: effort, residual: [v, w], weight: [0.1, 0.05] }
      terminal:
        - { name: goal, residual: [x, "y"], reference: [gx, gy], weight: 20 }
    solver:
      max_iterations: 30
