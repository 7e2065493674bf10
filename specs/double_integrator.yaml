# yaml-language-server: $schema=../docs/spec.schema.json
# A discrete-time double integrator: the smallest linear MPC, with a soft speed limit and a
# terminal constraint. Shows that mpcgen is not shaped around the flagship.
name: double_integrator
description: Position and velocity of a unit mass pushed by a bounded force, discrete time.

parameters:
  h: { value: 0.05, unit: s, description: sample time of the discrete model }
  a_max: { value: 2.0, unit: m/s^2, description: largest acceleration command }
  v_max: { value: 1.5, unit: m/s, description: speed limit (soft) }

models:
  cart:
    states:
      p: { unit: m, description: position }
      v: { lower: "-v_max", upper: v_max, soft: { l1: 100, l2: 10 }, unit: m/s, description: velocity }
    inputs:
      a: { lower: "-a_max", upper: a_max, unit: m/s^2, description: acceleration command }
    online:
      p_ref: { unit: m, lower: -5, upper: 5, description: position reference }
    dynamics:
      discrete:
        p: "p + h * v + 0.5 * h^2 * a"
        v: "v + h * a"

problems:
  regulator:
    kind: linear
    models: [cart]
    dt: h
    horizon: 30
    cost:
      stage:
        - { name: tracking, residual: [p, v], reference: [p_ref, 0], weight: [[10, 1], [1, 1]] }
        - { name: effort, residual: a, weight: 0.1 }
      terminal:
        - { name: tracking, residual: [p, v], reference: [p_ref, 0], weight: [[100, 0], [0, 10]] }
    constraints:
      terminal:
        - { name: at_rest, expr: v, lower: -0.05, upper: 0.05 }
    solver:
      max_iterations: 25
      tolerance: 1e-9
