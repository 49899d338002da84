format: fuzzycloth/rules
version: 1
name: generated
operators: {and: min, or: probsum}
inputs:
  x0:
    universe: [-1000.0, -928.0]
    terms:
      a0:
        shape: smf
        params: [-959.5, -937.0]
      a1:
        shape: pimf
        params: [-959.5, -955.0, -955.0, -950.5]
      a2:
        shape: dsigmf
        params: [-1000.0, 1.38888888889, -982.0, 1.38888888889]
      a3:
        shape: smf
        params: [-995.5, -995.5]
      a4:
        shape: gauss2mf
        params: [-973.0, 7.2e-05, -928.0, 7.2]
    out_of_range: error
outputs:
  y0:
    universe: [5.0, 5.001]
    family:
      labels: [b0, b1, b2, b3, b4]
      shape: trapmf
      span: [5.0004375, 5.0008125]
      plateau: 1.0
    defuzzify: centroid
rules:
- if x0 is a0 then y0 is b0
- if x0 is a1 then y0 is b2
- if x0 is a2 then y0 is b1
- if x0 is a3 then y0 is b2
- if x0 is a4 then y0 is b0
- if x0 is a1 then y0 is b2
- if ((x0 is a0) or (x0 is a2)) and (x0 is a2) then y0 is b0
- {if: x0 is a1, then: y0 is b2, weight: 0.5}
- if x0 is a2 then y0 is b0
