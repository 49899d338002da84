format: fuzzycloth/rules
version: 1
name: generated
operators: {and: min, or: probsum}
inputs:
  x0:
    universe: [-0.012, 0.488]
    terms:
      a0:
        shape: trapmf
        params: [0.0505, 0.363, 0.363, 0.488]
      a1:
        shape: gaussmf
        params: [0.488, 0.01]
      a2:
        shape: zmf
        params: [0.113, 0.20675]
outputs:
  y0:
    universe: [-1.0, 9999.0]
    resolution: 200.0
    terms:
      b0:
        shape: zmf
        params: [3749.0, 3749.0]
      b1:
        shape: piecemf
        params: [1249.0, 1249.0, 1249.0]
      b2:
        shape: trimf
        params: [1874.0, 4999.0, 8124.0]
    defuzzify: centroid
    no_fire: 4999.0
rules:
- if x0 is a0 then y0 is b1
- if x0 is a1 then y0 is b0
- if x0 is a2 then y0 is b0
- {if: x0 is a0, then: y0 is b2}
