# Tuned by `fuzzycloth tune` (configs/tuning/across_dt.yaml).
# Base design: rules/paper_scaled.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 32 of 60; score: error_rms gmean 0.0120373
# Training cases: 2; command: fuzzycloth tune configs/tuning/across_dt.yaml -o plots/tuning/across_dt --quiet
format: fuzzycloth/rules
version: 1
name: tuned_across_dt
description: paper_scaled tuned by 'across_dt' (trial 32, score error_rms gmean 0.0120373)
inputs:
  effective_force:
    unit: force_scale
    universe: [-29.9335702402, 29.9335702402]
    points: 721
    terms:
      NB: {shape: trimf, params: [-35.5531723434, -24.313968137, -12.5925703946]}
      NM: {shape: trimf, params: [-24.313968137, -12.5925703946, -6.18945906535]}
      NS: {shape: trimf, params: [-12.5925703946, -6.18945906535, 0.0]}
      ZE: {shape: trimf, params: [-6.18945906535, 0.0, 6.18945906535]}
      PS: {shape: trimf, params: [0.0, 6.18945906535, 12.5925703946]}
      PM: {shape: trimf, params: [6.18945906535, 12.5925703946, 24.313968137]}
      PB: {shape: trimf, params: [12.5925703946, 24.313968137, 35.5531723434]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-27.5549991421, 27.5549991421]
    points: 241
    defuzzify: centroid
    terms:
      NB: {shape: trimf, params: [-27.5549991421, -18.3590673083, -9.30546090178]}
      NM: {shape: trimf, params: [-18.3590673083, -9.30546090178, -5.63914282184]}
      NS: {shape: trimf, params: [-9.30546090178, -5.63914282184, 0.0]}
      ZE: {shape: trimf, params: [-5.63914282184, 0.0, 5.63914282184]}
      PS: {shape: trimf, params: [0.0, 5.63914282184, 9.30546090178]}
      PM: {shape: trimf, params: [5.63914282184, 9.30546090178, 18.3590673083]}
      PB: {shape: trimf, params: [9.30546090178, 18.3590673083, 27.5549991421]}
rules:
- {if: effective_force is NB, then: displacement is NB}
- {if: effective_force is NM, then: displacement is NM}
- {if: effective_force is NS, then: displacement is NS}
- {if: effective_force is ZE, then: displacement is ZE}
- {if: effective_force is PS, then: displacement is PS}
- {if: effective_force is PM, then: displacement is PM}
- {if: effective_force is PB, then: displacement is PB}
