# 3-D point-mass drone with quadratic aerodynamic drag |v|*v (|v| smoothed by a small epsilon so
# its derivative exists at rest), acceleration inputs with the vertical thrust bounded away from
# zero ([2, 20] m/s^2), a hard tilt-cone and thrust-magnitude limit on the inputs, an L2-soft
# speed limit, a soft floor, online goal and wind, terminal cost, RK4 x 1, N = 30.
name: drone_drag
description: Point-mass drone flown to an online goal against an online wind, with a thrust cone.
parameters:
  g: { value: 9.81 }
  k_drag: { value: 0.08, unit: 1/m, description: drag coefficient over mass }
  eps_v: { value: 0.1, unit: m/s, description: smoothing of the speed at rest }
  tilt_max: { value: "30 * pi / 180", unit: rad }
  a_max: { value: 20, unit: m/s^2 }
  v_max: { value: 8, unit: m/s }
models:
  drone:
    states:
      px: { unit: m }
      py: { unit: m }
      pz: { lower: 0.5, upper: 30, soft: { l1: 200 }, unit: m }
      vx: { unit: m/s }
      vy: { unit: m/s }
      vz: { lower: -5, upper: 5, soft: { l1: 50 }, unit: m/s }
    inputs:
      ax: { lower: -10, upper: 10, unit: m/s^2, description: "thrust over mass, east" }
      ay: { lower: -10, upper: 10, unit: m/s^2, description: "thrust over mass, north" }
      az: { lower: 2, upper: a_max, unit: m/s^2, description: "thrust over mass, up" }
    online:
      wx: { lower: -5, upper: 5, default: 2, unit: m/s, description: wind east }
      wy: { lower: -5, upper: 5, default: -1, unit: m/s, description: wind north }
    dynamics:
      continuous:
        px: vx
        py: vy
        pz: vz
        vx: "ax - k_drag * sqrt((vx - wx)^2 + (vy - wy)^2 + vz^2 + eps_v^2) * (vx - wx)"
        vy: "ay - k_drag * sqrt((vx - wx)^2 + (vy - wy)^2 + vz^2 + eps_v^2) * (vy - wy)"
        vz: "az - g - k_drag * sqrt((vx - wx)^2 + (vy - wy)^2 + vz^2 + eps_v^2) * vz"
problems:
  goto:
    kind: nonlinear
    models: [drone]
    dt: 0.1
    horizon: 30
    online:
      gx: { lower: -20, upper: 20, default: 8 }
      gy: { lower: -20, upper: 20, default: -4 }
      gz: { lower: 1, upper: 20, default: 5 }
    cost:
      stage:
        - { name: position, residual: [px, py, pz], reference: [gx, gy, gz], weight: 1 }
        - { name: velocity, residual: [vx, vy, vz], weight: 0.1 }
        - { name: thrust, residual: ["ax / g", "ay / g", "az / g"], reference: [0, 0, 1], weight: 0.5 }
      terminal:
        - { name: position, residual: [px, py, pz, vx, vy, vz], reference: [gx, gy, gz, 0, 0, 0], weight: [20, 20, 20, 2, 2, 2] }
    constraints:
      path:
        - { name: tilt_cone, expr: "ax^2 + ay^2 - tan(tilt_max)^2 * az^2", upper: 0 }
        - { name: thrust_magnitude, expr: "ax^2 + ay^2 + az^2", upper: "a_max^2" }
        - { name: speed_limit, expr: "(vx^2 + vy^2 + vz^2) / v_max^2", upper: 1, soft: { l2: 100 } }
    solver:
      max_iterations: 40
      levenberg_marquardt: 1e-5
