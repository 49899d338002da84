format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: probsum}
inputs:
  x0:
    universe: [-1.0, 9999.0]
    family:
      labels: [a0, a1, a2]
      shape: gaussmf
      span: [-1.0, 9999.0]
outputs:
  y0:
    universe: [5.0, 10005.0]
    points: 11
    terms:
      b0:
        shape: piecemf
        params: [2505.0, 4380.0, 8130.0]
      b1:
        shape: trapmf
        params: [3130.0, 5005.0, 5005.0, 8755.0]
      b2:
        shape: gbellmf
        params: [5000.0, 1.0, 8755.0]
      b3:
        shape: zmf
        params: [6255.0, 6880.0]
      b4:
        shape: piecemf
        params: [5.0, 6255.0, 12505.0]
    defuzzify: lom
    no_fire: 5005.0
rules:
- if x0 is a0 then y0 is b2
- {if: x0 is a1, then: y0 is b3}
- if x0 is a2 then y0 is b0
- if (x0 is a2) or ((x0 is a2) or (x0 is a1)) then y0 is b2
