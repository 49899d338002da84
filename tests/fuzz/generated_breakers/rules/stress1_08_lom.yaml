format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: max}
inputs:
  x0:
    universe: [-1000.0, -999.999]
    terms:
      a0:
        shape: sigmf
        params: [-999.999, -10000000.0002]
      a1:
        shape: gbellmf
        params: [0.000999999999976, 4.0, -999.9994375]
      a2:
        shape: dsigmf
        params: [-999.999875, 10000.0000002, -999.999125, 10000.0000002]
outputs:
  y0:
    universe: [-1000.0, -998.0]
    family:
      labels: [b0, b1]
      shape: gbellmf
      span: [-998.875, -998.0]
    defuzzify: lom
    no_fire: -999.0
rules:
- {if: x0 is a0, then: y0 is b0}
- if x0 is a1 then y0 is b1
- {if: x0 is a2, then: y0 is b0}
- {if: (x0 is a2) and (x0 is not a0), then: y0 is b0, weight: 0.01}
- {if: not (x0 is a1), then: y0 is b0, weight: 0.5}
- {if: x0 is a2, then: y0 is b1}
- {if: x0 is a2, then: y0 is b0}
