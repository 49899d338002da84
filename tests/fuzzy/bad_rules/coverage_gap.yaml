# expect: no rule for output 'y' fires where x in [4, 6]; add rules or terms that cover it, or declare 'no_fire: VALUE'
# at: 12:3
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
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
