# 9-term triangular design
# Same universes and operating spans as rules/paper.yaml (input -27..27 inside +-36, output
# -0.009..0.009 inside +-0.012) so that designs can be compared on the cloth.
format: fuzzycloth/rules
version: 1
name: tri9
description: Nine evenly spaced triangles.
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.01
    family: {labels: [NH, NB, NM, NS, ZE, PS, PM, PB, PH], shape: trimf, span: [-27, 27]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-5
    defuzzify: centroid
    # the outer terms end before the universe does: beyond them no rule fires
    no_fire: 0.0
    family: {labels: [NH, NB, NM, NS, ZE, PS, PM, PB, PH], shape: trimf, span: [-0.009, 0.009]}
rules:
  - if effective_force is NH then displacement is NH
  - if effective_force is NB then displacement is NB
  - if effective_force is NM then displacement is NM
  - if effective_force is NS then displacement is NS
  - if effective_force is ZE then displacement is ZE
  - if effective_force is PS then displacement is PS
  - if effective_force is PM then displacement is PM
  - if effective_force is PB then displacement is PB
  - if effective_force is PH then displacement is PH
