# expect: universe [1, 0] of 'y' must have low < high
# at: 13:15
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
outputs:
  y:
    universe: [1, 0]
    terms:
      lo: {shape: trimf, params: [-1, 1, 2]}
      hi: {shape: trimf, params: [0, 1.5, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
