format: fuzzycloth/tune
version: 1
name: claim_dt003
description: 'Seven triangles (rules/paper_scaled.yaml: the paper''s terms in the scene''s units) on the paper''s flag at dt = 0.03 over 5 s. Free: the input''s scale (the force range the terms span), the output''s scale (the slope against dt^2/m: 1 is symplectic Euler, which is unstable here since omega_max dt = 2.3 > 2), and the breakpoints of both variables (symmetric, each increment within x0.5..x2). Held out: the hanging cloth and a five times stiffer flag, both at dt 0.03 for 5 s.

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
    - 0.1
    - 2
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
    stepper.dt: 0.03
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
  axes:
  - key: stepper.dt
    log:
      from: 0.001
      to: 0.1
      num: 1000000000000
validation:
  scene:
  - ../hanging_cloth.yaml
  - ../paper_flag.yaml
  set:
    stepper.dt: 0.03
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
  axes:
  - name: stiffness
    key:
    - springs.structural.stiffness
    - springs.shear.stiffness
    - springs.bend.stiffness
    values:
    - 180
    - 900
objective:
  metric: error_rms
  aggregate: gmean
non_ok:
  penalty: 10.0
sampler:
  name: tpe
  seed: 7
  startup_trials: 20
budget:
  trials: 150
  batch: 2
goals:
- cases: training
  where:
    scene: '

      '
  outcome: ok
