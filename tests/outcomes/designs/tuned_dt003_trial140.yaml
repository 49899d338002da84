# Tuned by `fuzzycloth tune` (configs/tuning/claim_dt003.yaml).
# Base design: rules/paper_scaled.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 140 of 150; score: error_rms gmean 0.0333116
# Training cases: 1; command: fuzzycloth tune configs/tuning/claim_dt003.yaml -o plots/tuning/claim_dt003 --workers 2 --quiet
format: fuzzycloth/rules
version: 1
name: tuned_dt003
description: paper_scaled tuned by 'claim_dt003' (trial 140, score error_rms gmean 0.0333116)
inputs:
  effective_force:
    unit: force_scale
    universe: [-18.6428101606, 18.6428101606]
    points: 721
    terms:
      NB: {shape: trimf, params: [-21.3640281514, -15.9215921698, -6.73137163171]}
      NM: {shape: trimf, params: [-15.9215921698, -6.73137163171, -2.77010176348]}
      NS: {shape: trimf, params: [-6.73137163171, -2.77010176348, 0.0]}
      ZE: {shape: trimf, params: [-2.77010176348, 0.0, 2.77010176348]}
      PS: {shape: trimf, params: [0.0, 2.77010176348, 6.73137163171]}
      PM: {shape: trimf, params: [2.77010176348, 6.73137163171, 15.9215921698]}
      PB: {shape: trimf, params: [6.73137163171, 15.9215921698, 21.3640281514]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-7.52395679803, 7.52395679803]
    points: 241
    defuzzify: centroid
    terms:
      NB: {shape: trimf, params: [-7.52395679803, -4.53581258891, -3.65000442261]}
      NM: {shape: trimf, params: [-4.53581258891, -3.65000442261, -1.98192181697]}
      NS: {shape: trimf, params: [-3.65000442261, -1.98192181697, 0.0]}
      ZE: {shape: trimf, params: [-1.98192181697, 0.0, 1.98192181697]}
      PS: {shape: trimf, params: [0.0, 1.98192181697, 3.65000442261]}
      PM: {shape: trimf, params: [1.98192181697, 3.65000442261, 4.53581258891]}
      PB: {shape: trimf, params: [3.65000442261, 4.53581258891, 7.52395679803]}
rules:
- {if: effective_force is NB, then: displacement is NB}
- {if: effective_force is NM, then: displacement is NM}
- {if: effective_force is NS, then: displacement is NS}
- {if: effective_force is ZE, then: displacement is ZE}
- {if: effective_force is PS, then: displacement is PS}
- {if: effective_force is PM, then: displacement is PM}
- {if: effective_force is PB, then: displacement is PB}
