format: [position, displacement, force, effective_force]
version: 1
name: paper_flag
description: Table 2 of the paper, fuzzy step, dt = 0.01.
cloth:
  grid: [18, 16]
  spacing: 1.0
  mass: 0.3
  origin: [0, 0, 0]
  axis_i: [1, 0, 0]
  axis_j: [0, -1, 0]
springs:
  structural: {stiffness: 180}
  shear: {stiffness: 180}
  bend: {stiffness: 180}
pins:
- node: [0, 0]
- node: [0, 15]
stepper:
  method: fuzzy
  dt: 0.01
  duration: 5.0
  max_strain: 5.0
  controller: {rules: ../rules/paper.yaml, input: effective_force, output: displacement}
probes:
  nodes:
  - [8, 7]
  quantities: fuzzycloth/scene
reference: {method: DOP853, rtol: 1.0e-10, atol: 1.0e-12}
outputs:
  plots: [probes, energy, strain, cloth]
  cloth_times: [0.5, 2.0, 5.0]
