format: fuzzycloth/rules
version: 1
name: wide3_slow
inputs:
  effective_force:
    universe: [-400, 400]
    resolution: 0.5
    terms:
      N: {shape: trimf, params: [-800, -400, 0]}
      Z: {shape: trimf, params: [-400, 0, 400]}
      P: {shape: trimf, params: [0, 400, 800]}
outputs:
  displacement:
    universe: [-0.0733333, 0.0733333]
    points: 401
    defuzzify: centroid
    terms:
      N: {shape: trimf, params: [-0.146667, -0.0733333, 0]}
      Z: {shape: trimf, params: [-0.0733333, 0, 0.0733333]}
      P: {shape: trimf, params: [0, 0.0733333, 0.146667]}
rules:
  - if effective_force is N then displacement is N
  - if effective_force is Z then displacement is Z
  - if effective_force is P then displacement is P
