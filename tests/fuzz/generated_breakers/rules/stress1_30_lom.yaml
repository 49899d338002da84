format: fuzzycloth/rules
version: 1
name: generated
operators: {and: product, or: probsum}
inputs:
  x0:
    universe: [-0.012, 1.988]
    terms:
      a0:
        shape: gbellmf
        params: [0.5, 0.01, 0.988]
      a1:
        shape: psigmf
        params: [0.738, -0.05, 1.613, -1.0]
      a2:
        shape: gauss2mf
        params: [0.238, 1.0, 1.363, 0.5]
      a3:
        shape: trapmf
        params: [0.863, 0.988, 1.988, 2.488]
      a4:
        shape: psigmf
        params: [0.113, -5.0, -0.012, 5.0]
outputs:
  y0:
    universe: [0.001, 2.001]
    points: 201
    family:
      labels: [b0, b1, b2, b3]
      shape: gbellmf
      span: [0.001, 2.001]
    defuzzify: lom
rules:
- if x0 is a0 then y0 is b3
- if x0 is a1 then y0 is b1
- if x0 is a2 then y0 is b0
- {if: x0 is a3, then: y0 is b3}
- {if: x0 is a4, then: y0 is b0}
