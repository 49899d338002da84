# 7-term Gaussian design
# Same universes and operating spans as rules/paper.yaml (input -27..27 inside +-36, output
# -0.009..0.009 inside +-0.012) so that designs can be compared on the cloth.
format: fuzzycloth/rules
version: 1
name: gauss7
description: Seven Gaussians, sigma = half the spacing.
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.01
    family: {labels: [NB, NM, NS, ZE, PS, PM, PB], shape: gaussmf, span: [-27, 27], width: 0.5}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-5
    defuzzify: centroid
    family: {labels: [NB, NM, NS, ZE, PS, PM, PB], shape: gaussmf, span: [-0.009, 0.009], width: 0.5}
rules:
  - if effective_force is NB then displacement is NB
  - if effective_force is NM then displacement is NM
  - if effective_force is NS then displacement is NS
  - if effective_force is ZE then displacement is ZE
  - if effective_force is PS then displacement is PS
  - if effective_force is PM then displacement is PM
  - if effective_force is PB then displacement is PB
