# A tuning small enough for a test through the CLI: three terms, one free scale, a 3 x 3 cloth
# for 0.1 s without a reference, a random sampler.
format: fuzzycloth/tune
version: 1
name: tiny
rules: ../study/data/tri3.yaml
free:
  scales:
    - {variable: effective_force, with: displacement, range: [0.5, 4]}
training:
  scene: ../study/data/tiny.yaml
  set: {stepper.dt: 0.02, stepper.duration: 0.1, outputs.plots: [], outputs.cloth_times: [], reference.method: none,
        stepper.controller.input: effective_force, stepper.controller.output: displacement}
objective: {metric: max_strain, aggregate: mean}
non_ok: {penalty: 10.0}
sampler: {name: random, seed: 5}
budget: {trials: 2, batch: 1}
baselines: []
