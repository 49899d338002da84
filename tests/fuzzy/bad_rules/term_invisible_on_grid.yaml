# expect: term 'mid' of 'x' is zero everywhere on the universe's 3 points
# at: 11:7
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    points: 3
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      mid: {shape: trimf, params: [1, 2, 3]}
      hi: {shape: trimf, params: [0, 10, 20]}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is mid then y is lo
  - if x is hi then y is hi
