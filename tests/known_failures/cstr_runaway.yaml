# The classic exothermic CSTR (Ca ~ 0.5, T ~ 350 K, weights 1000 / 0.01 / 0.001): its generated tests fail
# in the thermal-runaway part of its state box, where one RK4 step of 0.05 min diverges numerically
# (see the README's row; not a scaling problem: cstr_hand_scaled.yaml fails the same cases).
name: cstr
parameters:
  k0: { value: 7.2e10, unit: 1/min }
  EoR: { value: 8750, unit: K }
  dH: { value: -5.0e4 }
  rho_cp: { value: 239 }
  UA: { value: 5.0e4 }
  V: { value: 100 }
  q: { value: 100 }
  Tf: { value: 350 }
  Caf: { value: 1 }
models:
  reactor:
    states:
      Ca: { lower: 0, upper: 1, unit: mol/L }
      T: { lower: 300, upper: 400, soft: { l1: 100 }, unit: K }
    inputs:
      Tc: { lower: 250, upper: 350, unit: K }
    dynamics:
      continuous:
        Ca: "q / V * (Caf - Ca) - k0 * exp(-EoR / T) * Ca"
        T: "q / V * (Tf - T) - dH / rho_cp * k0 * exp(-EoR / T) * Ca + UA / (V * rho_cp) * (Tc - T)"
problems:
  regulate:
    kind: nonlinear
    models: [reactor]
    dt: 0.05
    horizon: 30
    online:
      Ca_ref: { lower: 0.1, upper: 0.9, default: 0.5 }
    cost:
      stage:
        - { residual: [Ca, T, Tc], reference: [Ca_ref, 350, 300], weight: [1000, 0.01, 0.001] }
      terminal:
        - { residual: Ca, reference: Ca_ref, weight: 10000 }
