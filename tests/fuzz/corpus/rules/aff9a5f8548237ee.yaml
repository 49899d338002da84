format: fuzzycloth/rules
version: 1
name: paper
description: trimf
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.01
    terms:
      NB:
        shape: trimf
        params: [-36, -27, -18]
      NM:
        shape: trimf
        params: [-27, -18, -9]
      NS:
        shape: trimf
        params: [-18, -9, 0]
      ZE:
        shape: trimf
        params: [-9, 0, 9]
      PS:
        shape: trimf
        params: [0, 9, 18]
      PM:
        shape: trimf
        params: [9, 18, 27]
      PB: -0.005999
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-05
    defuzzify: centroid
    no_fire: 0.0
    terms:
      NB:
        shape: trimf
        params: [-0.012, -0.009, -0.005999]
      NM:
        shape: trimf
        p:rams:
        - -0.009
        - shape: trimf
          params: [18, 27, 36]
        - -0.003001
      NS:
        shape: trimf
        params: [-0.005999, -0.003001, 0]
      ZE:
        shape: trimf
        params: [-0.003001, 0, 0.003001]
      PS:
        shape: trimf
        params: [0, 0.003001, 0.005999]
      PM:
        shape: trimf
        params: [0.003001, 0.005999, 0.009]
      PB:
        shape: 'Seven-rule Mamdani system of the seed paper (Tables 3-4, Fig. 6).
          The operating range of the input is -27..27 and of the output -0.009..0.009;
          the universes reach +-36 and +-0.012 so that the outer triangles are whole.
          Slope 0.009/27 = dt^2/m at dt=0.01, m=0.3.

          '
        params: [0.005999, 0.009, 0.01201]
rules: [if effective_force is NB then displacement is NB, if effective_force is NM
    then displacement is NM, if effective_force is NS then displacement is NS, if
    effective_force is ZE then displacement is ZE, if effective_force is PS then displacement
    is PS, if effective_force is PM then displacement is PM, if effective_force is
    PB then displacement is PB]
