# The paper's seven triangular terms, stated in the scene's own units (issue 13 item 1), the
# starting design of the shipped tunings that follow the scene (configs/tuning/claim_dt003.yaml,
# configs/tuning/across_dt.yaml).
#
# Input: effective force in units of the scene's force scale F_s = m|g| + |wind| per node
# (4.945 N on the paper's flag, so the peaks at +-5.4 F_s are the paper's +-27 N there).
# Output: displacement in units of dt^2/m * F_s per node, so the identity curve (output = input)
# is symplectic Euler at every dt and mass; the paper's own file is this curve at dt 0.01, m 0.3.
# One difference from rules/paper.yaml, outside the operating range only: the outer triangles
# reach past the universe's ends, so an input clipped to an end still fires its outer rule (the
# output saturates at the outer peak instead of dropping to no_fire = 0, which freezes the node).
format: fuzzycloth/rules
version: 1
name: paper_scaled
description: >
  The paper's seven triangles (Tables 3-4, Fig. 6) in the scene's units: input in force scales,
  output in dt^2/m force scales per node, slope 1 = symplectic Euler at any dt and mass; outer
  terms saturate at the universe's ends.
inputs:
  effective_force:
    unit: force_scale
    universe: [-7.2, 7.2]
    points: 721
    terms:
      NB: {shape: trimf, params: [-9.0, -5.4, -3.6]}
      NM: {shape: trimf, params: [-5.4, -3.6, -1.8]}
      NS: {shape: trimf, params: [-3.6, -1.8, 0.0]}
      ZE: {shape: trimf, params: [-1.8, 0.0, 1.8]}
      PS: {shape: trimf, params: [0.0, 1.8, 3.6]}
      PM: {shape: trimf, params: [1.8, 3.6, 5.4]}
      PB: {shape: trimf, params: [3.6, 5.4, 9.0]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-7.2, 7.2]
    points: 241
    defuzzify: centroid
    terms:
      NB: {shape: trimf, params: [-7.2, -5.4, -3.6]}
      NM: {shape: trimf, params: [-5.4, -3.6, -1.8]}
      NS: {shape: trimf, params: [-3.6, -1.8, 0.0]}
      ZE: {shape: trimf, params: [-1.8, 0.0, 1.8]}
      PS: {shape: trimf, params: [0.0, 1.8, 3.6]}
      PM: {shape: trimf, params: [1.8, 3.6, 5.4]}
      PB: {shape: trimf, params: [3.6, 5.4, 7.2]}
rules:
  - if effective_force is NB then displacement is NB
  - if effective_force is NM then displacement is NM
  - if effective_force is NS then displacement is NS
  - if effective_force is ZE then displacement is ZE
  - if effective_force is PS then displacement is PS
  - if effective_force is PM then displacement is PM
  - if effective_force is PB then displacement is PB
