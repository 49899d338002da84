format: fuzzycloth/rules
version: 1
name: generated
inputs:
  x0:
    universe: [-1.0, 71.0]
    points: 11
    terms:
      a0:
        shape: dsigmf
        params: [17.0, 1.38888888889, 53.0, 1.38888888889]
      a1:
        shape: pimf
        params: [-19.0, 35.0, 35.0, 53.0]
      a2:
        shape: gaussmf
        params: [57.5, 7.2]
      a3:
        shape: zmf
        params: [35.0, 71.0]
      a4:
        shape: piecemf
        params: [57.5, 57.5, 57.5]
    out_of_range: clip
outputs:
  y0:
    universe: [5.0, 7.0]
    family:
      labels: [b0, b1]
      shape: trapmf
      span: [5.0, 7.0]
      plateau: 0.5
    defuzzify: bisector
rules: [if x0 is a0 then y0 is b0, if x0 is a1 then y0 is b0, if x0 is a2 then y0 is b1, if x0 is a3 then y0 is b0, if x0 is a4 then y0 is b1]
