# expect: rule 2: 'x' has no term 'hig' (did you mean 'hi'?); its terms: lo, hi
# at: 22:18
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
  - if x is lo then y is lo
  - name: a condition folded over lines
    if: >-
      x is hi and
        not x is hig
    then: y is hi
