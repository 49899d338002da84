format: fuzzycloth/rules
version: 1
name: small
inputs:
  e:
    universe: [-1, 1]
    points: 201
    terms:
      N: {shape: trimf, params: [-2, -1, 0]}
      Z: {shape: trimf, params: [-1, 0, 1]}
      P: {shape: trimf, params: [0, 1, 2]}
outputs:
  u:
    universe: [-1, 1]
    points: 201
    terms:
      N: {shape: trimf, params: [-1.5, -0.8, 0]}
      Z: {shape: trimf, params: [-0.5, 0, 0.5]}
      P: {shape: trimf, params: [0, 0.8, 1.5]}
rules:
  - if e is N then u is N
  - if e is Z then u is Z
  - if e is P then u is P
