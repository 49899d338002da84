format: fuzzycloth/rules
version: 1
name: generated
operators: {and: min, or: probsum}
inputs:
  x0:
    universe: [-10.0, 0.0]
    terms:
      a0:
        shape: pimf
        params: [-8.75, -7.5, -6.875, -1.875]
outputs:
  y0:
    universe: [-1.0, 0.0]
    points: 201
    terms:
      b0:
        shape: dsigmf
        params: [-0.6875, 10.0, -0.1875, 10.0]
      b1:
        shape: sigmf
        params: [-0.125, 0.1]
      b2:
        shape: trimf
        params: [-0.625, -0.375, -0.0625]
    defuzzify: centroid
  y1:
    universe: [0.0, 10.0]
    terms:
      b0:
        shape: dsigmf
        params: [-2.5, 1000.0, 10.0, 1000.0]
    defuzzify: lom
rules:
- if x0 is a0 then y0 is b1
- {if: x0 is not a0, then: y1 is b0}
- {if: x0 is a0, then: y1 is b0}
- if (not (x0 is a0)) and (not (x0 is a0)) then y0 is b2 and y1 is b0
