format: fuzzycloth/rules
version: 1
name: generated
inputs:
  x0:
    universe: [-36.0, 36.0]
    terms:
      a0:
        shape: dsigmf
        params: [-4.5, 0.00138888888889, 0.0, 0.00138888888889]
      a1:
        shape: gauss2mf
        params: [18.0, 1.44, 22.5, 7200.0]
      a2:
        shape: dsigmf
        params: [0.0, 0.138888888889, 27.0, 0.138888888889]
      a3:
        shape: gauss2mf
        params: [-13.5, 7.2, 13.5, 72.0]
    out_of_range: error
outputs:
  y0:
    universe: [-10.0, 62.0]
    resolution: 1.44
    terms:
      b0:
        shape: trimf
        params: [-10.0, -5.5, 30.5]
      b1:
        shape: piecemf
        params: [-10.0, 12.5, 57.5]
      b2:
        shape: gauss2mf
        params: [26.0, 18.0, 44.0, 7.2]
      b3:
        shape: smf
        params: [44.0, 44.0]
      b4:
        shape: piecemf
        params: [-10.0, 26.0, 57.5]
    defuzzify: centroid
    no_fire: 26.0
rules:
- if x0 is a0 then y0 is b0
- if x0 is a1 then y0 is b2
- {if: x0 is a2, then: y0 is b1}
- if x0 is a3 then y0 is b1
- if not (x0 is a1) then y0 is b3
- {if: x0 is not a0, then: y0 is b1, weight: 0.01}
