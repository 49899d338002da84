# expect: unknown key 'parms' (did you mean 'params'?)
# at: 10:25
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [-1, 1]
    terms:
      N: {shape: trimf, params: [-2, -1, 0]}
      Z: {shape: trimf, parms: [-1, 0, 1]}
      P: {shape: trimf, params: [0, 1, 2]}
outputs:
  y:
    universe: [-1, 1]
    terms:
      N: {shape: trimf, params: [-2, -1, 0]}
      Z: {shape: trimf, params: [-1, 0, 1]}
      P: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is N then y is N
  - if x is Z then y is Z
  - if x is P then y is P
