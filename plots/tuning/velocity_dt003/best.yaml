# Tuned by `fuzzycloth tune` (configs/tuning/velocity_dt003.yaml).
# Base design: configs/tuning/designs/own_velocity.yaml
# Objective: gmean of error_rms over the cases (minimize); non-ok cases count as 10
# Trial: 21 of 30; score: error_rms gmean 0.0117675
# Training cases: 1; command: fuzzycloth tune configs/tuning/velocity_dt003.yaml -o plots/tuning/velocity_dt003 --quiet
format: fuzzycloth/rules
version: 1
name: velocity_dt003
description: own_velocity tuned by 'velocity_dt003' (trial 21, score error_rms gmean 0.0117675)
operators:
  and: product
  or: max
inputs:
  effective_force:
    unit: force_scale
    observe: effective_force
    universe: [-10.0484340743, 10.0484340743]
    points: 601
    terms:
      NB: {shape: trimf, params: [-15.1757630888, -10.0484340743, -7.18842633912]}
      NS: {shape: trimf, params: [-10.0484340743, -7.18842633912, 0.0]}
      ZE: {shape: trimf, params: [-7.18842633912, 0.0, 7.18842633912]}
      PS: {shape: trimf, params: [0.0, 7.18842633912, 10.0484340743]}
      PB: {shape: trimf, params: [7.18842633912, 10.0484340743, 15.1757630888]}
  velocity:
    observe: velocity
    universe: [-9.05590137336, 9.05590137336]
    points: 601
    terms:
      NB: {shape: trimf, params: [-13.5763741305, -9.05590137336, -4.08072867076]}
      NS: {shape: trimf, params: [-9.05590137336, -4.08072867076, 0.0]}
      ZE: {shape: trimf, params: [-4.08072867076, 0.0, 4.08072867076]}
      PS: {shape: trimf, params: [0.0, 4.08072867076, 9.05590137336]}
      PB: {shape: trimf, params: [4.08072867076, 9.05590137336, 13.5763741305]}
outputs:
  displacement:
    unit: dt2_over_m
    universe: [-10.0754611169, 10.0754611169]
    points: 1459
    defuzzify: centroid
    terms:
      NB_NB: {shape: trapmf, params: [-10.043672968, -10.0298520336, -9.89164269048, -9.87782175616]}
      NB_NS: {shape: trapmf, params: [-9.62351656473, -9.60969563042, -9.47148628725, -9.45766535293]}
      NB_ZE: {shape: trapmf, params: [-9.20474225494, -9.19092132062, -9.05271197745, -9.03889104314]}
      NB_PS: {shape: trapmf, params: [-8.78596794514, -8.77214701082, -8.63393766766, -8.62011673334]}
      NB_PB: {shape: trapmf, params: [-8.36581154191, -8.35199060759, -8.21378126443, -8.19996033011]}
      NS_NB: {shape: trapmf, params: [-5.48276464344, -5.46894370913, -5.33073436596, -5.31691343164]}
      NS_NS: {shape: trapmf, params: [-5.06260824021, -5.0487873059, -4.91057796273, -4.89675702841]}
      NS_ZE: {shape: trapmf, params: [-4.64383393042, -4.6300129961, -4.49180365293, -4.47798271862]}
      NS_PS: {shape: trapmf, params: [-4.22505962062, -4.2112386863, -4.07302934314, -4.05920840882]}
      NS_PB: {shape: trapmf, params: [-3.80490321739, -3.79108228308, -3.65287293991, -3.63905200559]}
      ZE_NB: {shape: trapmf, params: [-0.921303481553, -0.907482547236, -0.769273204069, -0.755452269752]}
      ZE_NS: {shape: trapmf, params: [-0.502114543726, -0.48829360941, -0.350084266243, -0.336263331926]}
      ZE_ZE: {shape: trapmf, params: [-0.0829256059003, -0.0691046715836, 0.0691046715836, 0.0829256059003]}
      ZE_PS: {shape: trapmf, params: [0.336263331926, 0.350084266243, 0.48829360941, 0.502114543726]}
      ZE_PB: {shape: trapmf, params: [0.755452269752, 0.769273204069, 0.907482547236, 0.921303481553]}
      PS_NB: {shape: trapmf, params: [3.63905200559, 3.65287293991, 3.79108228308, 3.80490321739]}
      PS_NS: {shape: trapmf, params: [4.05920840882, 4.07302934314, 4.2112386863, 4.22505962062]}
      PS_ZE: {shape: trapmf, params: [4.47798271862, 4.49180365293, 4.6300129961, 4.64383393042]}
      PS_PS: {shape: trapmf, params: [4.89675702841, 4.91057796273, 5.0487873059, 5.06260824021]}
      PS_PB: {shape: trapmf, params: [5.31691343164, 5.33073436596, 5.46894370913, 5.48276464344]}
      PB_NB: {shape: trapmf, params: [8.19996033011, 8.21378126443, 8.35199060759, 8.36581154191]}
      PB_NS: {shape: trapmf, params: [8.62011673334, 8.63393766766, 8.77214701082, 8.78596794514]}
      PB_ZE: {shape: trapmf, params: [9.03889104314, 9.05271197745, 9.19092132062, 9.20474225494]}
      PB_PS: {shape: trapmf, params: [9.45766535293, 9.47148628725, 9.60969563042, 9.62351656473]}
      PB_PB: {shape: trapmf, params: [9.87782175616, 9.89164269048, 10.0298520336, 10.043672968]}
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
