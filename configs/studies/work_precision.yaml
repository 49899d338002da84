# Error against run time: every stepper and every design in rules/ over dt 0.001 .. 0.05,
# on the paper's flag (wind) and on the hanging cloth (no wind).
# Run: fuzzycloth study configs/studies/work_precision.yaml -o plots/studies/work_precision
format: fuzzycloth/study
version: 1
name: work_precision
description: >
  Error of each method against the scene's reference solution (rms over all nodes and all
  comparison times, and at the end) against the CPU time it spends per simulated second, for
  every stepper and, for the fuzzy step, every rule file in rules/, over dt from 0.001 to 0.05.
  Each scene runs 2 s; one reference per scene (DOP853, rtol 1e-10), shared by all its cases.
scene: [../paper_flag.yaml, ../hanging_cloth.yaml]
set:
  stepper.duration: 2.0
  outputs.plots: []
  outputs.cloth_times: []
  probes.nodes: []
groups:
  - name: all dt
    axes:
      - name: method
        variants:
          - {label: forward_euler, set: {stepper.method: forward_euler, stepper.controller: null}}
          - {label: symplectic_euler, set: {stepper.method: symplectic_euler, stepper.controller: null}}
          - {label: implicit_euler, set: {stepper.method: implicit_euler, stepper.controller: null}}
          - {label: linear, set: {stepper.method: linear, stepper.controller: null}}
          - {label: "fuzzy {rules}", set: {stepper.method: fuzzy}, rules: "../../rules/*.yaml"}
      - {key: stepper.dt, values: [0.001, 0.002, 0.005, 0.01, 0.02, 0.025, 0.05]}
  # Every one-input rule base, whatever its defuzzifier (bisector and mom included), is a
  # compiled table now, so every design runs over the full dt range.
metrics: [outcome, outcome_reason, dt, steps, ms_per_step, cpu_s, cpu_s_per_sim_s, max_strain,
          frozen_components, saturated_share, error_rms, error_final, error_max, accuracy, error_relative,
          speed_factor, energy_gain_share]
report:
  kind: work_precision
  title: Error against run time
