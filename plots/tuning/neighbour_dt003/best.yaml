# Tuned by `fuzzycloth tune` (configs/tuning/neighbour_dt003.yaml).
# Base design: rules/neighbour_force.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 35 of 40; score: error_rms gmean 0.00805089
# Training cases: 1; command: fuzzycloth tune configs/tuning/neighbour_dt003.yaml -o plots/tuning/neighbour_dt003 --quiet
format: fuzzycloth/rules
version: 1
name: neighbour_dt003
description: neighbour_force tuned by 'neighbour_dt003' (trial 35, score error_rms gmean 0.00805089)
operators:
  and: product
  or: max
inputs:
  effective_force:
    unit: force_scale
    observe: effective_force
    universe: [-10.3871918518, 10.3871918518]
    points: 601
    terms:
      NB: {shape: trimf, params: [-22.750585161, -10.3871918518, -6.38924231008]}
      NS: {shape: trimf, params: [-10.3871918518, -6.38924231008, 0.0]}
      ZE: {shape: trimf, params: [-6.38924231008, 0.0, 6.38924231008]}
      PS: {shape: trimf, params: [0.0, 6.38924231008, 10.3871918518]}
      PB: {shape: trimf, params: [6.38924231008, 10.3871918518, 22.750585161]}
  neighbour_force:
    unit: force_scale
    observe: neighbour_force
    universe: [-17.7215531734, 17.7215531734]
    points: 601
    terms:
      NB: {shape: trimf, params: [-26.697346585, -17.7215531734, -5.83023741728]}
      NS: {shape: trimf, params: [-17.7215531734, -5.83023741728, 0.0]}
      ZE: {shape: trimf, params: [-5.83023741728, 0.0, 5.83023741728]}
      PS: {shape: trimf, params: [0.0, 5.83023741728, 17.7215531734]}
      PB: {shape: trimf, params: [5.83023741728, 17.7215531734, 26.697346585]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-9.57408329698, 9.57408329698]
    points: 1737
    defuzzify: centroid
    terms:
      NB_NB: {shape: trapmf, params: [-9.55202319722, -9.54099314734, -8.98949065327, -8.97846060339]}
      NB_NS: {shape: trapmf, params: [-8.82403990505, -8.81300985517, -8.26150736111, -8.25047731122]}
      NB_ZE: {shape: trapmf, params: [-8.09605661289, -8.085026563, -7.53352406894, -7.52249401906]}
      NB_PS: {shape: trapmf, params: [-7.36807332072, -7.35704327084, -6.80554077677, -6.79451072689]}
      NB_PB: {shape: trapmf, params: [-6.64009002855, -6.62905997867, -6.0775574846, -6.06652743472]}
      NS_NB: {shape: trapmf, params: [-5.64738553923, -5.63635548935, -5.08485299529, -5.07382294541]}
      NS_NS: {shape: trapmf, params: [-4.91940224707, -4.90837219719, -4.35686970312, -4.34583965324]}
      NS_ZE: {shape: trapmf, params: [-4.1914189549, -4.18038890502, -3.62888641095, -3.61785636107]}
      NS_PS: {shape: trapmf, params: [-3.46343566273, -3.45240561285, -2.90090311879, -2.8898730689]}
      NS_PB: {shape: trapmf, params: [-2.73545237057, -2.72442232068, -2.17291982662, -2.16188977674]}
      ZE_NB: {shape: trapmf, params: [-1.74274788125, -1.73171783137, -1.1802153373, -1.16918528742]}
      ZE_NS: {shape: trapmf, params: [-1.01476458908, -1.0037345392, -0.452232045134, -0.441201995253]}
      ZE_ZE: {shape: trapmf, params: [-0.286781296914, -0.275751247033, 0.275751247033, 0.286781296914]}
      ZE_PS: {shape: trapmf, params: [0.441201995253, 0.452232045134, 1.0037345392, 1.01476458908]}
      ZE_PB: {shape: trapmf, params: [1.16918528742, 1.1802153373, 1.73171783137, 1.74274788125]}
      PS_NB: {shape: trapmf, params: [2.16188977674, 2.17291982662, 2.72442232068, 2.73545237057]}
      PS_NS: {shape: trapmf, params: [2.8898730689, 2.90090311879, 3.45240561285, 3.46343566273]}
      PS_ZE: {shape: trapmf, params: [3.61785636107, 3.62888641095, 4.18038890502, 4.1914189549]}
      PS_PS: {shape: trapmf, params: [4.34583965324, 4.35686970312, 4.90837219719, 4.91940224707]}
      PS_PB: {shape: trapmf, params: [5.07382294541, 5.08485299529, 5.63635548935, 5.64738553923]}
      PB_NB: {shape: trapmf, params: [6.06652743472, 6.0775574846, 6.62905997867, 6.64009002855]}
      PB_NS: {shape: trapmf, params: [6.79451072689, 6.80554077677, 7.35704327084, 7.36807332072]}
      PB_ZE: {shape: trapmf, params: [7.52249401906, 7.53352406894, 8.085026563, 8.09605661289]}
      PB_PS: {shape: trapmf, params: [8.25047731122, 8.26150736111, 8.81300985517, 8.82403990505]}
      PB_PB: {shape: trapmf, params: [8.97846060339, 8.98949065327, 9.54099314734, 9.55202319722]}
rules:
- {if: effective_force is NB and neighbour_force is NB, then: displacement is NB_NB}
- {if: effective_force is NB and neighbour_force is NS, then: displacement is NB_NS}
- {if: effective_force is NB and neighbour_force is ZE, then: displacement is NB_ZE}
- {if: effective_force is NB and neighbour_force is PS, then: displacement is NB_PS}
- {if: effective_force is NB and neighbour_force is PB, then: displacement is NB_PB}
- {if: effective_force is NS and neighbour_force is NB, then: displacement is NS_NB}
- {if: effective_force is NS and neighbour_force is NS, then: displacement is NS_NS}
- {if: effective_force is NS and neighbour_force is ZE, then: displacement is NS_ZE}
- {if: effective_force is NS and neighbour_force is PS, then: displacement is NS_PS}
- {if: effective_force is NS and neighbour_force is PB, then: displacement is NS_PB}
- {if: effective_force is ZE and neighbour_force is NB, then: displacement is ZE_NB}
- {if: effective_force is ZE and neighbour_force is NS, then: displacement is ZE_NS}
- {if: effective_force is ZE and neighbour_force is ZE, then: displacement is ZE_ZE}
- {if: effective_force is ZE and neighbour_force is PS, then: displacement is ZE_PS}
- {if: effective_force is ZE and neighbour_force is PB, then: displacement is ZE_PB}
- {if: effective_force is PS and neighbour_force is NB, then: displacement is PS_NB}
- {if: effective_force is PS and neighbour_force is NS, then: displacement is PS_NS}
- {if: effective_force is PS and neighbour_force is ZE, then: displacement is PS_ZE}
- {if: effective_force is PS and neighbour_force is PS, then: displacement is PS_PS}
- {if: effective_force is PS and neighbour_force is PB, then: displacement is PS_PB}
- {if: effective_force is PB and neighbour_force is NB, then: displacement is PB_NB}
- {if: effective_force is PB and neighbour_force is NS, then: displacement is PB_NS}
- {if: effective_force is PB and neighbour_force is ZE, then: displacement is PB_ZE}
- {if: effective_force is PB and neighbour_force is PS, then: displacement is PB_PS}
- {if: effective_force is PB and neighbour_force is PB, then: displacement is PB_PB}
