self: &s [*s]
# The seed paper's experiment (its Table 2), as a flag on a pole driven by wind.
#
# From the paper, exactly:  mass array (18, 16), spring constant 180, damping constant 3,
# mass 0.3 per point, wind force (2.0, 0.0, 0.1) per point, dt 0.01.
#
# Chosen here, because the paper does not say (each choice is ours):
#  * orientation: i (18 nodes) runs along the flag's length, in +x (downwind); j (16 nodes)
#    runs down the pole, in -y. y is up.
#  * the two fixed points: the two ends of the hoist edge, nodes (0,0) and (0,15), i.e.
#    where a flag is tied to its pole.
#  * spacing 1.0: with k = 180 and a wind of 2.0 on each of 288 points (576 in all) held
#    by two points, the springs at the pins stretch by about 0.3-0.6 length units whatever
#    the spacing; a spacing of 1 keeps that strain below 1 (see the report).
#  * gravity 9.81 downwards (-y), in the same length unit.
#  * all three spring families (structural, shear, bend) with the one constant 180; no
#    spring damping (the paper names only the velocity damping F = -C_d v).
#  * wind as a constant force on every point (the plain reading of "wind force").
format: fuzzycloth/scene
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
forces:
  gravity: [0, -9.81, 0]
  damping: 3.0
  wind: {force: [2.0, 0.0, 0.1]}
pins:
  - {node: [0, 0]}
  - {node: [0, 15]}
stepper:
  method: fuzzy
  dt: 0.01
  duration: 5.0
  max_strain: 5.0
  controller:
    rules: ../rules/paper.yaml
    input: effective_force
    output: displacement
probes:
  nodes: [[8, 7]]
  quantities: [position, displacement, force, effective_force]
reference:
  method: DOP853
  rtol: 1.0e-10
  atol: 1.0e-12
outputs:
  plots: [probes, energy, strain, cloth]
  cloth_times: [0.5, 2.0, 5.0]
