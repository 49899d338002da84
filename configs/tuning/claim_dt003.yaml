# The paper's claim: a seven-rule fuzzy step that moves the flag at dt = 0.03 over the full 5 s.
# Goal (issue 13): ok (not frozen, saturated, wrong_speed, unstable or diverged), rms error at most implicit
# Euler's at dt 0.03, step cost at most 1.2x symplectic Euler's, each goal also on the held-out
# cases (the flag over 10 and 20 s, another grid, mass, wind, stiffness and dt). The report says
# whether the best design found meets it.
# Run: fuzzycloth tune configs/tuning/claim_dt003.yaml -o plots/tuning/claim_dt003
format: fuzzycloth/tune
version: 1
name: claim_dt003
description: >
  Seven triangles (rules/paper_scaled.yaml: the paper's terms in the scene's units) on the
  paper's flag at dt = 0.03 over 5 s. Free: the input's scale (the force range the terms span),
  the output's scale (the slope against dt^2/m: 1 is symplectic Euler, which is unstable here
  since omega_max dt = 2.3 > 2), and the breakpoints of both variables (symmetric, each
  increment within x0.5..x2). Held out: the flag over 10 and 20 s, and on a 24 x 24 grid, at
  mass 0.2, in a doubled wind, five times stiffer and at dt 0.025 and 0.035.
rules: ../../rules/paper_scaled.yaml
free:
  scales:
    - {variable: effective_force, range: [0.25, 8]}
    - {variable: displacement, range: [0.1, 2]}
  terms:
    - {variable: effective_force, symmetric: true, range: [0.5, 2]}
    - {variable: displacement, symmetric: true, range: [0.5, 2]}
training:
  scene: ../paper_flag.yaml
  set:
    stepper.dt: 0.03
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
validation:
  # held out: no case of training (the same scene, dt and length is refused); the training flag
  # judged over the long run, and flags no tuning saw (another grid, mass, wind, stiffness, dt)
  scene: ../paper_flag.yaml
  set:
    stepper.dt: 0.03
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
  axes:
    - name: held_out
      variants:
        - {label: 10 s, set: {stepper.duration: 10.0}}
        - {label: 20 s, set: {stepper.duration: 20.0}}
        - {label: grid 24x24, set: {cloth.grid: [24, 24]}}
        - {label: mass 0.2, set: {cloth.mass: 0.2}}
        - {label: wind x2, set: {forces.wind.force: [4.0, 0.0, 0.2]}}
        - {label: stiffness x5, set: {springs.structural.stiffness: 900, springs.shear.stiffness: 900,
                                      springs.bend.stiffness: 900}}
        - {label: dt 0.025, set: {stepper.dt: 0.025}}
        - {label: dt 0.035, set: {stepper.dt: 0.035}}
objective: {metric: error_rms, aggregate: gmean}
non_ok: {penalty: 10.0}
sampler: {name: tpe, seed: 7, startup_trials: 20}
budget: {trials: 150, batch: 2}
goals:
  - {name: "ok at dt 0.03 on the flag (5 s)", cases: training, outcome: ok}
  - {name: "rms error at most implicit Euler's at dt 0.03", cases: training, metric: error_rms, at_most: implicit_euler}
  - {name: "step cost at most 1.2x symplectic Euler's (ms per step)", cases: training, metric: ms_per_step,
     at_most: symplectic_euler, factor: 1.2}
  - {name: "ok over 10 and 20 s", cases: validation, where: {held_out: [10 s, 20 s]}, outcome: ok}
