format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: max}
inputs:
  x0:
    universe: [-0.012, 9999.988]
    family:
      labels: [a0, a1, a2, a3, a4]
      shape: trimf
      span: [-0.012, 9999.988]
outputs:
  y0:
    universe: [-36.0, -34.0]
    terms:
      b0:
        shape: trapmf
        params: [-36.5, -35.875, -35.625, -34.25]
    defuzzify: lom
  y1:
    universe: [-1000.0, 9000.0]
    points: 11
    terms:
      b0:
        shape: dsigmf
        params: [2750.0, 0.01, 4625.0, 0.01]
    defuzzify: centroid
    no_fire: -1000.0
rules:
- if x0 is a0 then y0 is b0
- {if: x0 is a1, then: y0 is b0}
- {if: x0 is a2, then: y0 is b0}
- {if: x0 is a3, then: y0 is b0}
- if x0 is a4 then y0 is b0
- {if: x0 is a0, then: y0 is b0}
- {if: x0 is a0, then: y1 is b0}
- if x0 is a1 then y1 is b0
- {if: x0 is a2, then: y1 is b0}
- {if: x0 is a3, then: y1 is b0}
- if x0 is a4 then y1 is b0
- {if: (not (x0 is a2)) and ((x0 is a3) and (x0 is a0)), then: y1 is b0}
- if x0 is a0 then y1 is b0
- {if: x0 is not a4, then: y1 is b0, weight: 0.01}
- if (x0 is a0) and ((x0 is a1) or (x0 is a1)) then y1 is b0
