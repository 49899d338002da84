# expect: a second ': ' on this line
# at: 6:14
format: fuzzycloth/rules
version: 1
inputs:
  x: universe: [0, 10]
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
rules:
  - if x is lo then y is lo
