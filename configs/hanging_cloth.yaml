# A square cloth held at its two top corners, released flat and falling under gravity: no wind.
#
# The second scene of the shipped studies (the first is the paper's flag). Same material as the
# paper (k = 180 for all three families, drag 3, m = 0.3 per node) so that the paper's rule bases
# (designed for dt = 0.01, m = 0.3, effective force within +-36) apply; it starts horizontal, so
# it swings down and the strain at the pins peaks in the first second.
format: fuzzycloth/scene
version: 1
name: hanging_cloth
description: 10 x 10 cloth pinned at two corners, falling from horizontal under gravity, no wind.
cloth:
  grid: [10, 10]
  spacing: 1.0
  mass: 0.3
  origin: [0, 0, 0]
  axis_i: [0, 0, 1]      # i runs away from the pole, horizontally
  axis_j: [1, 0, 0]
springs:
  structural: {stiffness: 180}
  shear: {stiffness: 180}
  bend: {stiffness: 180}
forces:
  gravity: [0, -9.81, 0]
  damping: 3.0
pins:
  - {corner: top_left}
  - {corner: top_right}
stepper:
  method: fuzzy
  dt: 0.01
  duration: 2.0
  max_strain: 5.0
  controller:
    rules: ../rules/paper.yaml
    input: effective_force
    output: displacement
probes:
  nodes: [[9, 9]]
  quantities: [position, displacement]
reference:
  method: DOP853
  rtol: 1.0e-10
  atol: 1.0e-12
outputs:
  plots: [probes, energy, strain]
