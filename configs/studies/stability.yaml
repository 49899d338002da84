# Stability: a dt x stiffness map per stepper, and extreme cases.
# Run: fuzzycloth study configs/studies/stability.yaml -o plots/studies/stability
format: fuzzycloth/study
version: 1
name: stability
description: >
  Where each stepper stops being stable. An 8 x 8 hanging cloth (configs/hanging_cloth.yaml with
  cloth.grid [8, 8]) runs 1 s at each dt; the map varies the stiffness of all three spring
  families together from 10 to 1e5. The extreme cases keep k = 180. A run has diverged when its
  state is non-finite or a strain passes stepper.max_strain: 3 x the static strain of the cloth
  (fuzzycloth.scene.statics, an energy minimisation of the hanging cloth): 6.2 for the map and
  most extremes (the softest cloth, k = 10, hangs at a static strain of 2.055), 26 in the wind x100
  (static strain 8.58) and 10.3 with the heavy node (3.41). Numerical instability short of that is
  the energy criterion's (outcome unstable). No reference: these runs are judged by their outcome only.
scene: ../hanging_cloth.yaml
set:
  cloth.grid: [8, 8]
  stepper.duration: 1.0
  stepper.max_strain: 6.2           # 3 x 2.055, the static strain of the k = 10 cloth
  reference.method: none
  outputs.plots: []
  probes.nodes: []
axes:
  - name: method
    variants:
      - {label: forward_euler, set: {stepper.method: forward_euler, stepper.controller: null}}
      - {label: symplectic_euler, set: {stepper.method: symplectic_euler, stepper.controller: null}}
      - {label: implicit_euler, set: {stepper.method: implicit_euler, stepper.controller: null}}
      - {label: fuzzy, set: {stepper.method: fuzzy}}
groups:
  - name: map
    axes:
      - name: k
        key: [springs.structural.stiffness, springs.shear.stiffness, springs.bend.stiffness]
        values: [10, 100, 1000, 10000, 100000]
      - {key: stepper.dt, values: [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1]}
  - name: extremes
    axes:
      - name: case
        variants:
          - {label: baseline}
          - {label: "wind x10", set: {forces.wind: {force: [20.0, 0.0, 1.0]}}}
          - {label: "wind x100", set: {forces.wind: {force: [200.0, 0.0, 10.0]}, stepper.max_strain: 26}}   # 3 x 8.58
          - {label: "heavy node x1000", set: {cloth.heavy_nodes: [{node: [7, 7], mass: 300.0}], stepper.max_strain: 10.3}}   # 3 x 3.41
          - {label: "stretched x2", set: {initial.stretch: 2.0}}
          - {label: "thrown 10 m/s", set: {initial.velocity: [0.0, 10.0, 0.0]}}
          - {label: "pin released 0.5 s", set: {pins: [{corner: top_left}, {corner: top_right, release_at: 0.5}]}}
      - {key: stepper.dt, values: [0.001, 0.01, 0.03, 0.1]}
metrics: [outcome, outcome_reason, dt, steps, ms_per_step, max_strain, frozen_components, saturated_share,
          omega_max_rest, omega_max_deformed, speed_factor, energy_gain_share]
report:
  kind: stability
  title: Stability on stiff and extreme cases
