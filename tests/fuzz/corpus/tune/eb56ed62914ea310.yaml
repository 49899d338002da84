format: fuzzycloth/tune
version: 1
name: across_dt
description: 'Seven triangles stated in the scene''s units (rules/paper_scaled.yaml), tuned once on the paper''s flag at dt 0.01 and 0.03 (2 s each): the input''s and the output''s scale and the breakpoints of both variables (symmetric). Validated, unseen, on the flag and the hanging cloth over 5 s at dt 0.005, 0.01, 0.02, 0.03, 0.04 and 0.05.

  '
rules: ../../rules/paper_scaled.yaml
free:
  scales:
  - variable: effective_force
    range:
    - 0.25
    - 8
  - variable: displacement
    range:
    - 0.25
    - 4
  terms:
  - variable: effective_force
    symmetric: true
    range:
    - 0.5
    - 2
  - variable: displacement
    symmetric: true
    range:
    - 0.5
    - 2
training:
  scene: ../paper_flag.yaml
  set:
    stepper.duration: 2.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
  axes:
  - key: stepper.dt
    values:
    - 0.01
    - 0.03
validation:
  scene: '

    '
  set:
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
  axes:
  - key: stepper.dt
    values:
    - 0.005
    - 0.01
    - 0.02
    - 0.03
    - 0.04
    - 0.05
objective:
  metric: error_rms
  aggregate: gmean
non_ok:
  penalty: 10.0
sampler:
  name: tpe
  seed: 11
  startup_trials: 10
budget:
  trials: 60
  batch: 2
goals:
- name: ok on every validation case (dt 0.005 .. 0.05, flag and hanging cloth)
  cases: validation
  outcome: ok
