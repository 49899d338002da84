# expect: no_fire 2 lies outside the universe [0, 1] of 'y'
# at: 14:14
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-4, 0, 4]}
      hi: {shape: trimf, params: [6, 10, 14]}
outputs:
  y:
    universe: [0, 1]
    no_fire: 2
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
