# The paper's question at a user's real alternative, with a step that sees the node's velocity: a
# two-input design (the node's effective force and its velocity, configs/tuning/designs/own_velocity.yaml)
# tuned on the flag at dt = 0.03 over 5 s, against symplectic Euler with two substeps per step,
# judged again over 10 and 20 s and on flags no tuning saw. A velocity input can act on the step's
# inertia or damping: the search tells whether that buys a design that is ok and more accurate
# than two substeps.
# Run: fuzzycloth tune configs/tuning/velocity_dt003.yaml -o plots/tuning/velocity_dt003
format: fuzzycloth/tune
version: 1
name: velocity_dt003
description: >
  Own effective force and velocity to displacement (configs/tuning/designs/own_velocity.yaml: the
  plane 0.55 p + 0.1011 v, i.e. dx = r dt^2/m p + beta dt v with r = 0.55 and beta = 0.05 on the
  flag) on the paper's flag at dt = 0.03 over 5 s. Free: the scale of each input (the plane's
  coefficient of that input goes as 1 / scale: beta from 0.0125 to 0.2), the output's scale (both
  coefficients), and the symmetric breakpoints of both inputs. Held out: the flag over 10 and 20 s,
  on a 24 x 24 grid, at mass 0.2, in a doubled wind, five times stiffer and at dt 0.025 and 0.035.
rules: designs/own_velocity.yaml
free:
  scales:
    - {variable: effective_force, range: [0.5, 2]}
    - {variable: velocity, range: [0.25, 4]}
    - {variable: displacement, range: [0.5, 1.5]}
  terms:
    - {variable: effective_force, symmetric: true, range: [0.5, 2]}
    - {variable: velocity, symmetric: true, range: [0.5, 2]}
training:
  scene: ../paper_flag.yaml
  set:
    stepper.dt: 0.03
    stepper.duration: 5.0
    outputs.plots: []
    outputs.cloth_times: []
    probes.nodes: []
validation:
  # held out: no case of training; the training flag over the long run, and flags no tuning saw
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
baselines: [symplectic_euler, symplectic_euler_x2, implicit_euler]
objective: {metric: error_rms, aggregate: gmean}
non_ok: {penalty: 10.0}
sampler: {name: tpe, seed: 11, startup_trials: 10}
budget: {trials: 30, batch: 2}
goals:
  - {name: "ok at dt 0.03 on the flag (5 s)", cases: training, outcome: ok}
  - {name: "rms error below two-substep symplectic Euler's", cases: training, metric: error_rms,
     at_most: symplectic_euler_x2}
  - {name: "cost per step at most two-substep symplectic Euler's", cases: training, metric: ms_per_step,
     at_most: symplectic_euler_x2}
  - {name: "ok over 10 and 20 s", cases: validation, where: {held_out: [10 s, 20 s]}, outcome: ok}
  - {name: "rms error at most implicit Euler's over 10 and 20 s", cases: validation,
     where: {held_out: [10 s, 20 s]}, metric: error_rms, at_most: implicit_euler}
