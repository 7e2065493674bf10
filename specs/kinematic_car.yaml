# yaml-language-server: $schema=../docs/spec.schema.json
# A kinematic bicycle model tracking an online reference: a nonlinear MPC with a lateral
# acceleration limit as a nonlinear path constraint.
name: kinematic_car
description: Kinematic bicycle model of a car following a reference pose and speed.

parameters:
  L: { value: 2.7, unit: m, description: wheelbase }
  delta_max: { value: "30 * pi / 180", unit: rad, description: largest steering angle δ }
  a_lat_max: { value: 4.0, unit: m/s^2, description: largest lateral acceleration }
  W: { value: [[4.0, 0.0], [0.0, 4.0]], description: position tracking weight }

models:
  car:
    states:
      px: { unit: m, description: east position }
      py: { unit: m, description: north position }
      yaw: { unit: rad, description: heading ψ }
      v: { lower: 0, upper: 30, unit: m/s, description: speed }
    inputs:
      acc: { lower: -6, upper: 3, unit: m/s^2, description: longitudinal acceleration }
      delta: { lower: "-delta_max", upper: delta_max, unit: rad, description: steering angle δ }
    online:
      x_ref: { unit: m, lower: -50, upper: 50, description: reference east position }
      y_ref: { unit: m, lower: -50, upper: 50, description: reference north position }
      v_ref: { unit: m/s, lower: 0, upper: 20, description: reference speed }
    dynamics:
      continuous:
        px: "v * cos(yaw)"
        py: "v * sin(yaw)"
        yaw: "v * tan(delta) / L"
        v: acc

problems:
  tracking:
    kind: nonlinear
    models: [car]
    dt: 0.05
    horizon: 20
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { name: position, residual: [px, py], reference: [x_ref, y_ref], weight: W }
        - { name: speed, residual: v, reference: v_ref, weight: 1 }
        - { name: inputs, residual: [acc, delta], weight: [0.1, 1.0] }
      terminal:
        - { name: position, residual: [px, py], reference: [x_ref, y_ref], weight: "10 * 4" }
    constraints:
      path:
        - name: lateral_acceleration
          expr: "v^2 * tan(delta) / L"
          lower: "-a_lat_max"
          upper: a_lat_max
          soft: { l2: 1000 }
    solver:
      max_iterations: 60
      qp_max_iterations: 50
      levenberg_marquardt: 1e-6
