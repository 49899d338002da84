# A small tuning for the resume test: the hanging cloth, 0.2 s, one free scale.
format: fuzzycloth/tune
version: 1
name: resume
rules: ../../../rules/paper.yaml
free:
  scales:
    - {variable: effective_force, with: displacement, range: [0.5, 4]}
  terms:
    - {variable: displacement, symmetric: true, range: [0.9, 1.1], points: 121}
training:
  scene: ../../../configs/hanging_cloth.yaml
  set: {stepper.dt: 0.02, stepper.duration: 0.2, outputs.plots: [], reference.method: none}
objective: {metric: max_strain, aggregate: mean}
non_ok: {penalty: 10.0}
sampler: {name: random, seed: 5}
budget: {trials: 6, batch: 1}
baselines: []
