# Own force and velocity: a two-input design that sees the node's effective force and its velocity.
#
# displacement = 0.55 p + 0.1011 v (p the node's effective force in force scales, v its velocity
# in m/s; the output in dt^2/m force scales): on the paper's flag at dt 0.03 (m 0.3, force scale
# 4.945 N) the slope r = 0.55 against dt^2/m and a velocity slope beta = 0.05 against dt
# (dx = r dt^2/m p + beta dt v). A positive beta adds to the step's inertia: the slow modes move
# at about r / (1 - beta) of their real speed; the linearised step is stable at the loaded flag
# for r <= 0.634 at this beta (tune/stability.py), and a beta of 0.1 or more lifts the slow modes
# out of the unit circle. The rules put one output term on each pair of input peaks (5 x 5): a
# plateau 0.1 wide with sides one output point (0.01) wide, centred on the plane's value there;
# with 'and: product' the centroid is then close to the bilinear interpolation of those values,
# i.e. of the plane, inside the universes.
# Base design of configs/tuning/velocity_dt003.yaml; not a shipped rule file.
format: fuzzycloth/rules
version: 1
name: own_velocity
description: >
  Own effective force and velocity to displacement: the plane 0.55 p + 0.1011 v (p in force
  scales, v in m/s, the output in dt^2/m force scales).
operators: {and: product, or: max}
inputs:
  effective_force:
    unit: force_scale
    observe: effective_force
    universe: [-12.0, 12.0]
    points: 601
    terms:
      NB: {shape: trimf, params: [-18, -12, -6]}
      NS: {shape: trimf, params: [-12, -6, 0]}
      ZE: {shape: trimf, params: [-6, 0, 6]}
      PS: {shape: trimf, params: [0, 6, 12]}
      PB: {shape: trimf, params: [6, 12, 18]}
  velocity:
    observe: velocity
    universe: [-6.0, 6.0]
    points: 601
    terms:
      NB: {shape: trimf, params: [-9, -6, -3]}
      NS: {shape: trimf, params: [-6, -3, 0]}
      ZE: {shape: trimf, params: [-3, 0, 3]}
      PS: {shape: trimf, params: [0, 3, 6]}
      PB: {shape: trimf, params: [3, 6, 9]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-7.29, 7.29]
    points: 1459
    defuzzify: centroid
    terms:
      NB_NB: {shape: trapmf, params: [-7.267, -7.257, -7.157, -7.147]}
      NB_NS: {shape: trapmf, params: [-6.963, -6.953, -6.853, -6.843]}
      NB_ZE: {shape: trapmf, params: [-6.66, -6.65, -6.55, -6.54]}
      NB_PS: {shape: trapmf, params: [-6.357, -6.347, -6.247, -6.237]}
      NB_PB: {shape: trapmf, params: [-6.053, -6.043, -5.943, -5.933]}
      NS_NB: {shape: trapmf, params: [-3.967, -3.957, -3.857, -3.847]}
      NS_NS: {shape: trapmf, params: [-3.663, -3.653, -3.553, -3.543]}
      NS_ZE: {shape: trapmf, params: [-3.36, -3.35, -3.25, -3.24]}
      NS_PS: {shape: trapmf, params: [-3.057, -3.047, -2.947, -2.937]}
      NS_PB: {shape: trapmf, params: [-2.753, -2.743, -2.643, -2.633]}
      ZE_NB: {shape: trapmf, params: [-0.6666, -0.6566, -0.5566, -0.5466]}
      ZE_NS: {shape: trapmf, params: [-0.3633, -0.3533, -0.2533, -0.2433]}
      ZE_ZE: {shape: trapmf, params: [-0.06, -0.05, 0.05, 0.06]}
      ZE_PS: {shape: trapmf, params: [0.2433, 0.2533, 0.3533, 0.3633]}
      ZE_PB: {shape: trapmf, params: [0.5466, 0.5566, 0.6566, 0.6666]}
      PS_NB: {shape: trapmf, params: [2.633, 2.643, 2.743, 2.753]}
      PS_NS: {shape: trapmf, params: [2.937, 2.947, 3.047, 3.057]}
      PS_ZE: {shape: trapmf, params: [3.24, 3.25, 3.35, 3.36]}
      PS_PS: {shape: trapmf, params: [3.543, 3.553, 3.653, 3.663]}
      PS_PB: {shape: trapmf, params: [3.847, 3.857, 3.957, 3.967]}
      PB_NB: {shape: trapmf, params: [5.933, 5.943, 6.043, 6.053]}
      PB_NS: {shape: trapmf, params: [6.237, 6.247, 6.347, 6.357]}
      PB_ZE: {shape: trapmf, params: [6.54, 6.55, 6.65, 6.66]}
      PB_PS: {shape: trapmf, params: [6.843, 6.853, 6.953, 6.963]}
      PB_PB: {shape: trapmf, params: [7.147, 7.157, 7.257, 7.267]}
rules:
- {if: effective_force is NB and velocity is NB, then: displacement is NB_NB}
- {if: effective_force is NB and velocity is NS, then: displacement is NB_NS}
- {if: effective_force is NB and velocity is ZE, then: displacement is NB_ZE}
- {if: effective_force is NB and velocity is PS, then: displacement is NB_PS}
- {if: effective_force is NB and velocity is PB, then: displacement is NB_PB}
- {if: effective_force is NS and velocity is NB, then: displacement is NS_NB}
- {if: effective_force is NS and velocity is NS, then: displacement is NS_NS}
- {if: effective_force is NS and velocity is ZE, then: displacement is NS_ZE}
- {if: effective_force is NS and velocity is PS, then: displacement is NS_PS}
- {if: effective_force is NS and velocity is PB, then: displacement is NS_PB}
- {if: effective_force is ZE and velocity is NB, then: displacement is ZE_NB}
- {if: effective_force is ZE and velocity is NS, then: displacement is ZE_NS}
- {if: effective_force is ZE and velocity is ZE, then: displacement is ZE_ZE}
- {if: effective_force is ZE and velocity is PS, then: displacement is ZE_PS}
- {if: effective_force is ZE and velocity is PB, then: displacement is ZE_PB}
- {if: effective_force is PS and velocity is NB, then: displacement is PS_NB}
- {if: effective_force is PS and velocity is NS, then: displacement is PS_NS}
- {if: effective_force is PS and velocity is ZE, then: displacement is PS_ZE}
- {if: effective_force is PS and velocity is PS, then: displacement is PS_PS}
- {if: effective_force is PS and velocity is PB, then: displacement is PS_PB}
- {if: effective_force is PB and velocity is NB, then: displacement is PB_NB}
- {if: effective_force is PB and velocity is NS, then: displacement is PB_NS}
- {if: effective_force is PB and velocity is ZE, then: displacement is PB_ZE}
- {if: effective_force is PB and velocity is PS, then: displacement is PB_PS}
- {if: effective_force is PB and velocity is PB, then: displacement is PB_PB}
