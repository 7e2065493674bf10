# Three carts in three models, N = 100, active set: 269 of 300 constraints active at some optima; both methods 2-3.5e-6 from Clarabel.
name: three_carts
models:
  a:
    states: { xa: { lower: -5, upper: 5, soft: { l1: 100 } }, va: {} }
    inputs: { fa: { lower: -1, upper: 1 } }
    online: { xb_guess: { lower: -5, upper: 5 } }
    dynamics:
      discrete: { xa: "xa + 0.1 * va", va: "0.98 * va + 0.1 * fa" }
  b:
    states: { xb: {}, vb: {} }
    inputs: { fb: { lower: -1, upper: 1 } }
    dynamics:
      discrete: { xb: "xb + 0.1 * vb", vb: "0.98 * vb + 0.1 * fb" }
  c:
    states: { xc: {}, vc: {} }
    inputs: { fc: { lower: -0.5, upper: 0.5 } }
    dynamics:
      discrete: { xc: "xc + 0.1 * vc", vc: "0.97 * vc + 0.1 * fc" }
problems:
  line_up:
    kind: linear
    models: [a, b, c]
    dt: 0.1
    horizon: 100
    cost:
      stage:
        - { residual: ["xa - xb", "xb - xc"], weight: 1 }
        - { residual: [xa, va, vb, vc], weight: 0.1 }
        - { residual: [fa, fb, fc], weight: 0.5 }
    constraints:
      path:
        - { name: gap_ab, expr: "xa - xb", lower: -2, upper: 2, soft: { l1: 100 } }
      terminal:
        - { name: stop_c, expr: vc, lower: -0.1, upper: 0.1 }
    solver: { method: active_set }
