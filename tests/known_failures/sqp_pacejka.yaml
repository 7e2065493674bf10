# Dynamic bicycle with a simplified Pacejka tyre (sin(C atan(B alpha))), atan2: full SQP does not converge from rest.
name: bicycle
parameters:
  m: { value: 1500 }
  Iz: { value: 2500 }
  lf: { value: 1.2 }
  lr: { value: 1.4 }
  Bp: { value: 10 }
  Cp: { value: 1.9 }
  Dp: { value: 7000 }
models:
  car:
    states:
      vx: { lower: 1, upper: 40 }
      vy: {}
      r: {}
      ey: { lower: -2, upper: 2, soft: { l1: 1000 } }
      epsi: {}
    inputs:
      delta: { lower: -0.5, upper: 0.5 }
      Fx: { lower: -6000, upper: 3000 }
    online:
      v_ref: { lower: 5, upper: 30, default: 15 }
    dynamics:
      continuous:
        vx: "Fx / m + vy * r - Dp * sin(Cp * atan(Bp * (delta - atan2(vy + lf * r, vx)))) * sin(delta) / m"
        vy: "(Dp * sin(Cp * atan(Bp * (delta - atan2(vy + lf * r, vx)))) * cos(delta) + Dp * sin(Cp * atan(Bp * (-atan2(vy - lr * r, vx))))) / m - vx * r"
        r: "(lf * Dp * sin(Cp * atan(Bp * (delta - atan2(vy + lf * r, vx)))) * cos(delta) - lr * Dp * sin(Cp * atan(Bp * (-atan2(vy - lr * r, vx))))) / Iz"
        ey: "vx * sin(epsi) + vy * cos(epsi)"
        epsi: r
problems:
  drive:
    kind: nonlinear
    models: [car]
    dt: 0.05
    horizon: 30
    integrator: { rk4: { substeps: 1 } }
    cost:
      stage:
        - { residual: [vx, ey, epsi, delta, Fx], reference: [v_ref, 0, 0, 0, 0], weight: [1, 1, 1, 10, 1e-7] }
      terminal:
        - { residual: [ey, epsi], weight: 10 }
