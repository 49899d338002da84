# expect: no rule for output 'y' fires where x in [0, 10] and z in [-1, 0]
# at: 16:3
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
  z:
    universe: [-1, 1]
    terms:
      up: {shape: trimf, params: [0, 1, 2]}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo and z is up then y is lo
  - if x is hi and z is up then y is hi
