format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: max}
inputs:
  x0:
    universe: [-36.0, -35.0]
    family:
      labels: [a0, a1, a2]
      shape: gbellmf
      span: [-36.0, -35.0]
    out_of_range: error
outputs:
  y0:
    universe: [0.001, 0.501]
    points: 201
    terms:
      b0:
        shape: piecemf
        params: [0.34475, 0.40725, 0.46975]
    defuzzify: centroid
  y1:
    universe: [-10.0, -9.5]
    points: 11
    terms:
      b0:
        shape: trapmf
        params: [-10.125, -9.96875, -9.84375, -9.6875]
      b1:
        shape: psigmf
        params: [-9.71875, 20.0, -9.75, -20.0]
      b2:
        shape: gbellmf
        params: [5.0e-07, 50.0, -10.0]
      b3:
        shape: gaussmf
        params: [-9.8125, 0.01]
    defuzzify: centroid
rules:
- if x0 is a0 then y0 is b0
- if x0 is a1 then y0 is b0
- {if: x0 is a2, then: y0 is b0}
- {if: x0 is a0, then: y1 is b2}
- {if: x0 is a1, then: y1 is b0}
- if x0 is a2 then y1 is b1
