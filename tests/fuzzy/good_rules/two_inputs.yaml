# Two inputs, two outputs: and / or / not, parentheses, the product and probabilistic-sum
# operators, a weighted rule, a rule with two conclusions, several membership shapes and a
# family. Used by tests/fuzzy/test_equivalence.py against a hand-built skfuzzy system.
format: fuzzycloth/rules
version: 1
name: two_inputs
operators: {and: product, or: probsum}
inputs:
  error:
    universe: [-1, 1]
    resolution: 0.01
    terms:
      neg: {shape: trimf, params: [-2, -1, 0]}
      zero: {shape: gaussmf, params: [0, 0.3]}
      pos: {shape: trapmf, params: [0, 0.5, 1, 2]}
  rate:
    universe: [-2, 2]
    points: 201
    out_of_range: error
    family: {labels: [down, steady, up], shape: trimf, span: [-2, 2]}
outputs:
  action:
    universe: [-10, 10]
    resolution: 0.05
    defuzzify: centroid
    terms:
      low: {shape: trimf, params: [-10, -10, 0]}
      mid: {shape: gbellmf, params: [3, 2, 0]}
      high: {shape: trimf, params: [0, 10, 10]}
  gain:
    universe: [0, 1]
    points: 101
    terms:
      small: {shape: zmf, params: [0.1, 0.6]}
      large: {shape: smf, params: [0.4, 0.9]}
rules:
  - if error is neg and (rate is down or rate is not up) then action is low
  - if (error is zero or rate is steady) and not error is pos then action is mid
  - {if: error is pos or (rate is up and not (error is neg)), then: action is high, weight: 0.6}
  - if: error is zero
    then: [action is mid, gain is small]
  - name: far from zero
    if: error is neg or error is pos
    then: gain is large
    weight: 0.8
