# A valid rule file with two inputs: neither says what of each node it observes.
# Referenced by ../rule_file_two_inputs.yaml.
format: fuzzycloth/rules
version: 1
name: two_inputs
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.5
    terms:
      N: {shape: trimf, params: [-72, -36, 36]}
      P: {shape: trimf, params: [-36, 36, 72]}
  velocity:
    universe: [-1, 1]
    resolution: 0.05
    terms:
      N: {shape: trimf, params: [-2, -1, 1]}
      P: {shape: trimf, params: [-1, 1, 2]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-4
    defuzzify: centroid
    terms:
      N: {shape: trimf, params: [-0.024, -0.012, 0.012]}
      P: {shape: trimf, params: [-0.012, 0.012, 0.024]}
rules:
  - if effective_force is N and velocity is N then displacement is N
  - if effective_force is P or velocity is P then displacement is P
