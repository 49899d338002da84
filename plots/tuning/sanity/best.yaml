# Tuned by `fuzzycloth tune` (configs/tuning/sanity.yaml).
# Base design: rules/paper.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 25 of 30; score: error_rms gmean 0.00526937
# Training cases: 1; command: fuzzycloth tune configs/tuning/sanity.yaml -o plots/tuning/sanity --quiet
format: fuzzycloth/rules
version: 1
name: sanity
description: paper tuned by 'sanity' (trial 25, score error_rms gmean 0.00526937)
inputs:
  effective_force:
    universe: [-85.5062535652, 85.5062535652]
    points: 721
    terms:
      NB: {shape: trimf, params: [-85.5062535652, -66.4764026297, -44.0579404189]}
      NM: {shape: trimf, params: [-66.4764026297, -44.0579404189, -24.943873179]}
      NS: {shape: trimf, params: [-44.0579404189, -24.943873179, 0.0]}
      ZE: {shape: trimf, params: [-24.943873179, 0.0, 24.943873179]}
      PS: {shape: trimf, params: [0.0, 24.943873179, 44.0579404189]}
      PM: {shape: trimf, params: [24.943873179, 44.0579404189, 66.4764026297]}
      PB: {shape: trimf, params: [44.0579404189, 66.4764026297, 85.5062535652]}
outputs:
  displacement:
    universe: [-0.0328021982355, 0.032765077916]
    points: 241
    defuzzify: centroid
    no_fire: 0.0
    terms:
      NB: {shape: trimf, params: [-0.0328021982355, -0.0216289820766, -0.0143732910577]}
      NM: {shape: trimf, params: [-0.0216289820766, -0.0143732910577, -0.00894532745799]}
      NS: {shape: trimf, params: [-0.0143732910577, -0.00894532745799, 0.0]}
      ZE: {shape: trimf, params: [-0.00894532745799, 0.0, 0.00894532745799]}
      PS: {shape: trimf, params: [0.0, 0.00894532745799, 0.0143732910577]}
      PM: {shape: trimf, params: [0.00894532745799, 0.0143732910577, 0.0216289820766]}
      PB: {shape: trimf, params: [0.0143732910577, 0.0216289820766, 0.0328021982355]}
rules:
- {if: effective_force is NB, then: displacement is NB}
- {if: effective_force is NM, then: displacement is NM}
- {if: effective_force is NS, then: displacement is NS}
- {if: effective_force is ZE, then: displacement is ZE}
- {if: effective_force is PS, then: displacement is PS}
- {if: effective_force is PM, then: displacement is PM}
- {if: effective_force is PB, then: displacement is PB}
