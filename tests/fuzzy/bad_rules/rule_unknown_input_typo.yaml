# expect: rule 1: unknown input 'forse' in the condition (did you mean 'force'?); inputs: 'force'
# at: 18:23
format: fuzzycloth/rules
version: 1
inputs:
  force:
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
  - if force is lo or forse is hi then y is lo
  - if force is hi then y is hi
