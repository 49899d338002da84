# Every membership design in rules/ at dt 0.01 .. 0.1 on two scenes.
# Run: fuzzycloth study configs/studies/designs.yaml -o plots/studies/designs
format: fuzzycloth/study
version: 1
name: designs
description: >
  The fuzzy step with every rule file in rules/ on the paper's flag and the hanging cloth, 2 s
  each, at dt 0.01, 0.02, 0.03, 0.05 and 0.1: error against the scene's reference, outcome,
  time per step, and the largest dt of the sweep up to which the design's runs are ok.
scene: [../paper_flag.yaml, ../hanging_cloth.yaml]
set:
  stepper.method: fuzzy
  stepper.duration: 2.0
  outputs.plots: []
  outputs.cloth_times: []
  probes.nodes: []
axes:
  - {name: design, rules: ../../rules/*.yaml}
  - {key: stepper.dt, linear: {from: 0.005, to: 0.1, num: 100000}}
metrics: [outcome, outcome_reason, dt, steps, ms_per_step, cpu_s_per_sim_s, max_strain, frozen_components,
          saturated_share, error_rms, error_final, error_max, accuracy, error_relative, speed_factor,
          energy_gain_share]
report:
  kind: designs
  title: Membership designs compared
