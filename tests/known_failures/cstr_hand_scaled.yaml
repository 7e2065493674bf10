# The CSTR of cstr_runaway.yaml scaled by hand (Th = T/100 and Tch = Tc/100, the weights and the
# soft bound's l1 rescaled so that the problem is the same): its generated tests fail the same cases
# with the same statuses as the unscaled spec's, so scaling is not the cause (README, cstr_runaway.yaml).
name: cstrs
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
      Th: { lower: 3, upper: 4, soft: { l1: 10000 } }
    inputs:
      Tch: { lower: 2.5, upper: 3.5 }
    dynamics:
      continuous:
        Ca: "q / V * (Caf - Ca) - k0 * exp(-EoR / (100 * Th)) * Ca"
        Th: "(q / V * (Tf - 100 * Th) - dH / rho_cp * k0 * exp(-EoR / (100 * Th)) * Ca + UA / (V * rho_cp) * (100 * Tch - 100 * Th)) / 100"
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
        - { residual: [Ca, Th, Tch], reference: [Ca_ref, 3.5, 3.0], weight: [1000, 100, 10] }
      terminal:
        - { residual: Ca, reference: Ca_ref, weight: 10000 }
