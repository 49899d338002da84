# expect: rules must be a list, got a mapping
# at: 18:3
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
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  first: if x is lo then y is lo
  second: if x is hi then y is hi
