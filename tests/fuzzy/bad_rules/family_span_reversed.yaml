# expect: family span [10, 0] must have low < high
# at: 8:52
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    family: {labels: [lo, hi], shape: trimf, span: [10, 0]}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
