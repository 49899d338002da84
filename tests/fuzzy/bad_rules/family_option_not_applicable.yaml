# expect: 'width' does not apply to a trimf family
# at: 8:61
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    family: {labels: [lo, hi], shape: trimf, span: [0, 10], width: 0.5}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
