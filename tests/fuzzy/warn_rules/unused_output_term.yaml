# expect: term 'hi' of 'y' is not used by any rule
# at: 14:27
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
    universe: [0, 1]
    family: {labels: [lo, hi], shape: trimf, span: [0, 1]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is lo
