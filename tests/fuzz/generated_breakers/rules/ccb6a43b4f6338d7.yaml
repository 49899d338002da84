format: fuzzycloth/rules
version: 1
name: generated
inputs:
  x0:
    universe: [5.0, 5.024]
    points: 5
    terms:
      a0:
        shape: psigmf
        params: [5.015, -4166.66666667, 5.024, -4166.66666667]
  x1:
    universe: [0.0, 0.5]
    family:
      labels: [a0, a1]
      shape: trapmf
      span: [0.0, 0.5]
outputs:
  y0:
    universe: [-1000.0, -999.976]
    points: 201
    terms:
      b0:
        shape: trimf
        params: [-999.9835, -999.982, -999.9775]
      b1:
        shape: dsigmf
        params: [-1000.0, 4166.66666667, -999.997, 4166.66666667]
    defuzzify: centroid
  y1:
    universe: [-1.0, 0.0]
    family:
      labels: [b0, b1, b2]
      shape: trimf
      span: [-1.0, 0.0]
    defuzzify: mom
    no_fire: -0.5
rules:
- if x0 is a0 then y0 is b1
- {if: (x0 is a0) and (x1 is a0), then: y0 is b0, weight: 1.0e-12}
- {if: (not (x0 is a0)) and ((x0 is a0) and (x1 is a1)), then: y0 is b1, weight: 1.0e-12}
- {if: (x1 is a0) and (x0 is a0), then: y0 is b0, weight: 0.5}
- if x1 is a0 then y0 is b0
- if x0 is a0 then y1 is b1
- {if: not (x1 is a1), then: y1 is b1}
- if ((x1 is a0) and (x1 is a1)) and ((x1 is a1) and (x1 is not a1)) then y1 is b1
- {if: x1 is a0, then: y0 is b1 and y1 is b2}
