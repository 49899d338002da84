# The sanity tuning at a small budget, for CI: the paper's seven terms on the flag at dt = 0.01
# (1 s), a common scale on input and output and the output breakpoints free. The best design
# must come within 1.5x of symplectic Euler's rms error.
format: fuzzycloth/tune
version: 1
name: sanity_ci
rules: ../../../rules/paper.yaml
free:
  scales:
    - {variable: effective_force, with: displacement, range: [0.5, 8]}
  terms:
    - {variable: effective_force, symmetric: true, range: [0.8, 1.25], points: 361}
    - {variable: displacement, symmetric: true, range: [0.8, 1.25], points: 121}
training:
  scene: ../../../configs/paper_flag.yaml
  set: {stepper.dt: 0.01, stepper.duration: 1.0, outputs.plots: [], outputs.cloth_times: [], probes.nodes: []}
objective: {metric: error_rms, aggregate: gmean}
non_ok: {penalty: 10.0}
sampler: {name: tpe, seed: 3, startup_trials: 6}
budget: {trials: 8, batch: 2}
baselines: [symplectic_euler]
