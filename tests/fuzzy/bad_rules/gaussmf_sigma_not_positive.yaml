# expect: term 'hi': gaussmf parameter sigma must be > 0, got -2
# at: 10:36
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: gaussmf, params: [0, 2]}
      hi: {shape: gaussmf, params: [10, -2]}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
