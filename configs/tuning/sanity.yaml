# Sanity check of the tuner: the paper's seven terms at dt = 0.01 on the flag.
# A design whose output centres lie on the line dt^2/m * F is in this search space (the paper's own
# centres are on it; a common scale widens both universes to the forces the flag meets), so the best
# design must come within 1.5x of symplectic Euler's rms error. If it does not, the tuner is broken.
# Run: fuzzycloth tune configs/tuning/sanity.yaml -o plots/tuning/sanity
format: fuzzycloth/tune
version: 1
name: sanity
description: >
  The paper's seven triangular terms (rules/paper.yaml) tuned at dt = 0.01 on the paper's flag:
  a common scale on input and output, and the breakpoints of both variables (symmetric, each
  increment within x0.5..x2 of the paper's). Goal: rms error within 1.5x of symplectic Euler's.
rules: ../../rules/paper.yaml
free:
  scales:
    - {variable: effective_force, with: displacement, range: [0.5, 8]}
  terms:
    - {variable: effective_force, symmetric: true, range: [0.5, 2], points: 721}
    - {variable: displacement, symmetric: true, range: [0.5, 2], points: 241}
training:
  scene: ../paper_flag.yaml
  set:
    stepper.dt: 0.01
    stepper.duration: 2.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
validation:
  scene: [../paper_flag.yaml, ../hanging_cloth.yaml]
  set:
    stepper.dt: 0.01
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
objective: {metric: error_rms, aggregate: gmean}
non_ok: {penalty: 10.0}
sampler: {name: tpe, seed: 1, startup_trials: 8}
budget: {trials: 30, batch: 2}
goals:
  - {name: "rms error within 1.5x of symplectic Euler's (training: flag, dt 0.01, 2 s)", cases: training,
     metric: error_rms, at_most: symplectic_euler, factor: 1.5}
  - {name: "the same on the held-out 5 s flag and hanging cloth", cases: validation, metric: error_rms,
     at_most: symplectic_euler, factor: 1.5}
