# A two-input rule file whose inputs both observe the effective force.
# Referenced by ../rule_file_same_observation.yaml.
format: fuzzycloth/rules
version: 1
name: same_observation
inputs:
  own:
    observe: effective_force
    universe: [-36, 36]
    terms:
      N: {shape: trimf, params: [-72, -36, 36]}
      P: {shape: trimf, params: [-36, 36, 72]}
  again:
    observe: effective_force
    universe: [-36, 36]
    terms:
      N: {shape: trimf, params: [-72, -36, 36]}
      P: {shape: trimf, params: [-36, 36, 72]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    defuzzify: centroid
    terms:
      N: {shape: trimf, params: [-0.024, -0.012, 0.012]}
      P: {shape: trimf, params: [-0.012, 0.012, 0.024]}
rules:
  - if own is N and again is N then displacement is N
  - if own is P or again is P then displacement is P
