# Two objectives (NSGA-II): the largest ok dt and the mean max strain, on the hanging cloth.
format: fuzzycloth/tune
version: 1
name: pareto
rules: ../../../rules/paper_scaled.yaml
free:
  scales:
    - {variable: displacement, range: [0.25, 2]}
training:
  scene: ../../../configs/hanging_cloth.yaml
  set: {stepper.duration: 0.3, outputs.plots: [], reference.method: none}
  axes:
    - {key: stepper.dt, values: [0.01, 0.03]}
objective: {metric: max_strain, aggregate: mean}
second: {metric: dt, aggregate: max_ok}
non_ok: {penalty: 10.0}
sampler: {name: nsga2, seed: 2}
budget: {trials: 5, batch: 1}
baselines: []
