# Tuned by `fuzzycloth tune` (configs/tuning/claim_dt003.yaml).
# Base design: rules/paper_scaled.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 27 of 150; score: error_rms gmean 0.0349014
# Training cases: 1; command: fuzzycloth tune configs/tuning/claim_dt003.yaml -o plots/tuning/claim_dt003 --quiet
format: fuzzycloth/rules
version: 1
name: tuned_dt003
description: paper_scaled tuned by 'claim_dt003' (trial 27, score error_rms gmean 0.0349014)
inputs:
  effective_force:
    unit: force_scale
    universe: [-11.2828880447, 11.2828880447]
    points: 721
    terms:
      NB: {shape: trimf, params: [-14.7302064162, -7.83556967315, -5.2977854627]}
      NM: {shape: trimf, params: [-7.83556967315, -5.2977854627, -2.51865911456]}
      NS: {shape: trimf, params: [-5.2977854627, -2.51865911456, 0.0]}
      ZE: {shape: trimf, params: [-2.51865911456, 0.0, 2.51865911456]}
      PS: {shape: trimf, params: [0.0, 2.51865911456, 5.2977854627]}
      PM: {shape: trimf, params: [2.51865911456, 5.2977854627, 7.83556967315]}
      PB: {shape: trimf, params: [5.2977854627, 7.83556967315, 14.7302064162]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-7.16278280575, 7.16278280575]
    points: 241
    defuzzify: centroid
    terms:
      NB: {shape: trimf, params: [-7.16278280575, -4.37506971994, -2.67456536212]}
      NM: {shape: trimf, params: [-4.37506971994, -2.67456536212, -1.51102339872]}
      NS: {shape: trimf, params: [-2.67456536212, -1.51102339872, 0.0]}
      ZE: {shape: trimf, params: [-1.51102339872, 0.0, 1.51102339872]}
      PS: {shape: trimf, params: [0.0, 1.51102339872, 2.67456536212]}
      PM: {shape: trimf, params: [1.51102339872, 2.67456536212, 4.37506971994]}
      PB: {shape: trimf, params: [2.67456536212, 4.37506971994, 7.16278280575]}
rules:
- {if: effective_force is NB, then: displacement is NB}
- {if: effective_force is NM, then: displacement is NM}
- {if: effective_force is NS, then: displacement is NS}
- {if: effective_force is ZE, then: displacement is ZE}
- {if: effective_force is PS, then: displacement is PS}
- {if: effective_force is PM, then: displacement is PM}
- {if: effective_force is PB, then: displacement is PB}
