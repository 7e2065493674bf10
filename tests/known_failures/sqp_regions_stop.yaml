# A unicycle kept out of a box by soft big-M regions (L1 + L2): full SQP does not stop on 8 of 50 golden cases.
name: regions_nl
parameters:
  A_box: { value: [[1, 0], [-1, 0], [0, 1], [0, -1]] }
  k_box: { value: [1, 1, 1, 1] }
models:
  boat:
    states:
      px: {}
      py: {}
      hd: {}
    inputs:
      sp: { lower: 0, upper: 2 }
      rt: { lower: -0.8, upper: 0.8 }
    dynamics:
      continuous: { px: "sp * cos(hd)", py: "sp * sin(hd)", hd: rt }
problems:
  dock:
    kind: nonlinear
    models: [boat]
    dt: 0.2
    horizon: 25
    online:
      b1: { lower: 0, upper: 1 }
      b2: { lower: 0, upper: 1 }
      b3: { lower: 0, upper: 1 }
      b4: { lower: 0, upper: 1 }
      tx: { lower: -10, upper: 10, default: 5 }
    cost:
      stage:
        - { residual: [px, py], reference: [tx, 0], weight: 1 }
        - { residual: [sp, rt], weight: 0.1 }
    constraints:
      regions:
        - name: keep_out
          coordinates: ["px - 2", "py"]
          A: A_box
          k: k_box
          M: 50
          binaries: [b1, b2, b3, b4]
          max_active: 3
          soft: { l1: 200, l2: 10 }
