format: fuzzycloth/rules
version: 1
name: flat_cut_at_a_level
inputs:
  x:
    universe: [0, 10]
    points: 101
    terms:
      mid: {shape: trapmf, params: [-1, 2, 8, 11]}
      hi: {shape: trimf, params: [5, 10, 10]}
outputs:
  y:
    universe: [0, 2]
    points: 5
    terms:
      a: {shape: trimf, params: [0, 1, 2]}
      b: {shape: trimf, params: [1, 2, 2]}
    defuzzify: centroid
rules:
  - {if: x is mid, then: y is a, weight: 0.5}
  - if x is hi then y is b
