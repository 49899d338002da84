format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: max}
inputs:
  x0:
    universe: [-1.0, -0.999]
    points: 11
    terms:
      a0:
        shape: smf
        params: [-0.9995, -0.9994375]
outputs:
  y0:
    universe: [-10.0, -9.976]
    points: 101
    family:
      labels: [b0, b1, b2, b3]
      shape: gbellmf
      span: [-9.9865, -9.9805]
    defuzzify: bisector
    no_fire: -9.976
rules:
- {if: ((x0 is a0) and (x0 is a0)) or ((x0 is a0) and (x0 is a0)), then: y0 is b2, weight: 1.0e-12}
- {if: x0 is a0, then: y0 is b2, weight: 0.5}
- if x0 is a0 then y0 is b1
