# Own and neighbours' force: a two-input design that sees the node's structural neighbours.
#
# displacement = 0.59 p + 0.11 q (in dt^2/m force scales) with p the node's effective force and
# q the mean of its structural neighbours' (in force scales): the explicit Laplacian smoothing
# dx = r dt^2/m (p + 0.04 sum_j (p_j - p)) at r = 0.70, which the 4 neighbours make
# r (0.84 p + 0.16 q). The rules put one output term on each pair of input peaks (5 x 5): a
# plateau 0.5 wide with sides one output point (0.01) wide, centred on the plane's value there;
# with 'and: product' the centroid is then within about 2% (the sides' share of a clipped
# term's area) of the bilinear interpolation of those values, i.e. of the plane, inside the
# universes (+-12 force scales); clipped at their ends.
format: fuzzycloth/rules
version: 1
name: neighbour_force
description: >
  Own and neighbours' effective force to displacement: the plane 0.59 p + 0.11 q (in dt^2/m
  force scales), a Laplacian smoothing of the force at slope 0.70.
operators: {and: product, or: max}
inputs:
  effective_force:
    unit: force_scale
    observe: effective_force
    universe: [-12.0, 12.0]
    points: 601
    terms:
      NB: {shape: trimf, params: [-18.0, -12.0, -6.0]}
      NS: {shape: trimf, params: [-12.0, -6.0, 0.0]}
      ZE: {shape: trimf, params: [-6.0, 0.0, 6.0]}
      PS: {shape: trimf, params: [0.0, 6.0, 12.0]}
      PB: {shape: trimf, params: [6.0, 12.0, 18.0]}
  neighbour_force:
    unit: force_scale
    observe: neighbour_force
    universe: [-12.0, 12.0]
    points: 601
    terms:
      NB: {shape: trimf, params: [-18.0, -12.0, -6.0]}
      NS: {shape: trimf, params: [-12.0, -6.0, 0.0]}
      ZE: {shape: trimf, params: [-6.0, 0.0, 6.0]}
      PS: {shape: trimf, params: [0.0, 6.0, 12.0]}
      PB: {shape: trimf, params: [6.0, 12.0, 18.0]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-8.68, 8.68]
    points: 1737
    defuzzify: centroid
    terms:
      NB_NB: {shape: trapmf, params: [-8.66, -8.65, -8.15, -8.14]}
      NB_NS: {shape: trapmf, params: [-8.0, -7.99, -7.49, -7.48]}
      NB_ZE: {shape: trapmf, params: [-7.34, -7.33, -6.83, -6.82]}
      NB_PS: {shape: trapmf, params: [-6.68, -6.67, -6.17, -6.16]}
      NB_PB: {shape: trapmf, params: [-6.02, -6.01, -5.51, -5.5]}
      NS_NB: {shape: trapmf, params: [-5.12, -5.11, -4.61, -4.6]}
      NS_NS: {shape: trapmf, params: [-4.46, -4.45, -3.95, -3.94]}
      NS_ZE: {shape: trapmf, params: [-3.8, -3.79, -3.29, -3.28]}
      NS_PS: {shape: trapmf, params: [-3.14, -3.13, -2.63, -2.62]}
      NS_PB: {shape: trapmf, params: [-2.48, -2.47, -1.97, -1.96]}
      ZE_NB: {shape: trapmf, params: [-1.58, -1.57, -1.07, -1.06]}
      ZE_NS: {shape: trapmf, params: [-0.92, -0.91, -0.41, -0.4]}
      ZE_ZE: {shape: trapmf, params: [-0.26, -0.25, 0.25, 0.26]}
      ZE_PS: {shape: trapmf, params: [0.4, 0.41, 0.91, 0.92]}
      ZE_PB: {shape: trapmf, params: [1.06, 1.07, 1.57, 1.58]}
      PS_NB: {shape: trapmf, params: [1.96, 1.97, 2.47, 2.48]}
      PS_NS: {shape: trapmf, params: [2.62, 2.63, 3.13, 3.14]}
      PS_ZE: {shape: trapmf, params: [3.28, 3.29, 3.79, 3.8]}
      PS_PS: {shape: trapmf, params: [3.94, 3.95, 4.45, 4.46]}
      PS_PB: {shape: trapmf, params: [4.6, 4.61, 5.11, 5.12]}
      PB_NB: {shape: trapmf, params: [5.5, 5.51, 6.01, 6.02]}
      PB_NS: {shape: trapmf, params: [6.16, 6.17, 6.67, 6.68]}
      PB_ZE: {shape: trapmf, params: [6.82, 6.83, 7.33, 7.34]}
      PB_PS: {shape: trapmf, params: [7.48, 7.49, 7.99, 8.0]}
      PB_PB: {shape: trapmf, params: [8.14, 8.15, 8.65, 8.66]}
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
