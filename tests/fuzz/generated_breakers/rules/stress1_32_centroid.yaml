format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: probsum}
inputs:
  x0:
    universe: [-36.0, -35.976]
    points: 101
    terms:
      a0:
        shape: trapmf
        params: [-36.0, -35.9895, -35.988, -35.985]
      a1:
        shape: gbellmf
        params: [0.0024, 0.5, -35.976]
      a2:
        shape: trimf
        params: [-35.997, -35.994, -35.9835]
    out_of_range: clip
outputs:
  y0:
    universe: [-0.012, 71.988]
    points: 101
    terms:
      b0:
        shape: gaussmf
        params: [-0.012, 23.76]
      b1:
        shape: piecemf
        params: [22.488, 22.488, 22.488]
      b2:
        shape: psigmf
        params: [67.488, -1.38888888889, 53.988, 0.00138888888889]
      b3:
        shape: trimf
        params: [22.488, 53.988, 58.488]
      b4:
        shape: piecemf
        params: [26.988, 71.988, 71.988]
    defuzzify: centroid
rules:
- if x0 is a0 then y0 is b2
- {if: x0 is a1, then: y0 is b3}
- if x0 is a2 then y0 is b1
- {if: x0 is a1, then: y0 is b0, weight: 0.01}
- {if: ((x0 is a1) or (x0 is a0)) or ((x0 is a0) and (x0 is a0)), then: y0 is b2}
