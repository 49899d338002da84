# Tuned by `fuzzycloth tune` (configs/tuning/across_dt.yaml).
# Base design: rules/paper_scaled.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 9 of 60; score: error_rms gmean 0.014008
# Training cases: 2; command: fuzzycloth tune configs/tuning/across_dt.yaml -o plots/tuning/across_dt --workers 2 --quiet
format: fuzzycloth/rules
version: 1
name: tuned_across_dt
description: paper_scaled tuned by 'across_dt' (trial 9, score error_rms gmean 0.014008)
inputs:
  effective_force:
    unit: force_scale
    universe: [-25.2800660747, 25.2800660747]
    points: 721
    terms:
      NB: {shape: trimf, params: [-30.4009352534, -20.1591968961, -12.1649347688]}
      NM: {shape: trimf, params: [-20.1591968961, -12.1649347688, -5.3687274704]}
      NS: {shape: trimf, params: [-12.1649347688, -5.3687274704, 0.0]}
      ZE: {shape: trimf, params: [-5.3687274704, 0.0, 5.3687274704]}
      PS: {shape: trimf, params: [0.0, 5.3687274704, 12.1649347688]}
      PM: {shape: trimf, params: [5.3687274704, 12.1649347688, 20.1591968961]}
      PB: {shape: trimf, params: [12.1649347688, 20.1591968961, 30.4009352534]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-23.2041618433, 23.2041618433]
    points: 241
    defuzzify: centroid
    terms:
      NB: {shape: trimf, params: [-23.2041618433, -15.1191491213, -7.46140189132]}
      NM: {shape: trimf, params: [-15.1191491213, -7.46140189132, -4.24101761978]}
      NS: {shape: trimf, params: [-7.46140189132, -4.24101761978, 0.0]}
      ZE: {shape: trimf, params: [-4.24101761978, 0.0, 4.24101761978]}
      PS: {shape: trimf, params: [0.0, 4.24101761978, 7.46140189132]}
      PM: {shape: trimf, params: [4.24101761978, 7.46140189132, 15.1191491213]}
      PB: {shape: trimf, params: [7.46140189132, 15.1191491213, 23.2041618433]}
rules:
- {if: effective_force is NB, then: displacement is NB}
- {if: effective_force is NM, then: displacement is NM}
- {if: effective_force is NS, then: displacement is NS}
- {if: effective_force is ZE, then: displacement is ZE}
- {if: effective_force is PS, then: displacement is PS}
- {if: effective_force is PM, then: displacement is PM}
- {if: effective_force is PB, then: displacement is PB}
