format: fuzzycloth/rules
version: 1
name: tri3
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.5
    terms:
      N: {shape: trimf, params: [-72, -36, 0]}
      Z: {shape: trimf, params: [-36, 0, 36]}
      P: {shape: trimf, params: [0, 36, 72]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-4
    defuzzify: centroid
    terms:
      N: {shape: trimf, params: [-0.024, -0.012, 0]}
      Z: {shape: trimf, params: [-0.012, 0, 0.012]}
      P: {shape: trimf, params: [0, 0.012, 0.024]}
rules:
  - if effective_force is N then displacement is N
  - if effective_force is Z then displacement is Z
  - if effective_force is P then displacement is P
