# The paper's seven rules (Fig. 6) as a zero-order Takagi-Sugeno system: the input terms of
# Table 3, and each conclusion a constant at the peak of the Mamdani design's Table 4 term.
# skfuzzy holds Mamdani systems only: this one is evaluated by fuzzycloth's pointwise evaluator.
format: fuzzycloth/rules
version: 1
name: paper_sugeno
kind: sugeno
description: >
  The seed paper's seven rules with constant conclusions at the Table 4 term centres, the
  weighted average of the firing rules (MATLAB's wtaver).
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.01
    terms:                      # Table 3
      NB: {shape: trimf, params: [-36, -27, -18]}
      NM: {shape: trimf, params: [-27, -18, -9]}
      NS: {shape: trimf, params: [-18, -9, 0]}
      ZE: {shape: trimf, params: [-9, 0, 9]}
      PS: {shape: trimf, params: [0, 9, 18]}
      PM: {shape: trimf, params: [9, 18, 27]}
      PB: {shape: trimf, params: [18, 27, 36]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    defuzzify: wtaver
    no_fire: 0.0                # at +-36 no rule fires: the mass point stops (as rules/paper.yaml)
    terms:                      # the peaks of Table 4's terms
      NB: {shape: constant, params: [-0.009]}
      NM: {shape: constant, params: [-0.005999]}
      NS: {shape: constant, params: [-0.003001]}
      ZE: {shape: constant, params: [0]}
      PS: {shape: constant, params: [0.003001]}
      PM: {shape: constant, params: [0.005999]}
      PB: {shape: constant, params: [0.009]}
rules:                          # Fig. 6
  - if effective_force is NB then displacement is NB
  - if effective_force is NM then displacement is NM
  - if effective_force is NS then displacement is NS
  - if effective_force is ZE then displacement is ZE
  - if effective_force is PS then displacement is PS
  - if effective_force is PM then displacement is PM
  - if effective_force is PB then displacement is PB
