format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: probsum}
inputs:
  x0:
    universe: [-0.012, 0.488]
    terms:
      a0:
        shape: zmf
        params: [-0.012, 0.238]
      a1:
        shape: smf
        params: [0.33175, 0.39425]
      a2:
        shape: pimf
        params: [-0.012, -0.012, -0.012, 0.4255]
      a3:
        shape: zmf
        params: [0.20675, 0.20675]
outputs:
  y0:
    universe: [-0.012, 9.988]
    terms:
      b0:
        shape: smf
        params: [9.363, 9.988]
      b1:
        shape: zmf
        params: [5.613, 5.613]
      b2:
        shape: gauss2mf
        params: [0.613, 0.2, 5.613, 1.0]
    defuzzify: centroid
    no_fire: -0.012
  y1:
    universe: [-0.012, 9.988]
    terms:
      b0:
        shape: zmf
        params: [4.988, 4.988]
      b1:
        shape: piecemf
        params: [0.613, 0.613, 9.988]
    defuzzify: bisector
rules:
- if x0 is a0 then y0 is b1
- if x0 is a1 then y0 is b0
- if x0 is a2 then y0 is b2
- if x0 is a3 then y0 is b1
- {if: (not (x0 is a2)) and (x0 is a1), then: y0 is b1, weight: 0.01}
- if x0 is a2 then y0 is b2
- if x0 is a2 then y0 is b0
- if x0 is a0 then y1 is b0
- if x0 is a1 then y1 is b1
- if x0 is a2 then y1 is b0
- if x0 is a3 then y1 is b0
- if x0 is a2 then y1 is b1
- {if: x0 is a1, then: y1 is b0}
- if ((x0 is a0) and (x0 is not a2)) and (x0 is a2) then y0 is b2 and y1 is b1
