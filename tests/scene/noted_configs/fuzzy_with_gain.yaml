# note: stepper.controller.gain ignored: the fuzzy controller takes rules
# at: 17:5
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: fuzzy
  dt: 0.01
  steps: 10
  controller:
    rules: ../../../rules/paper.yaml
    gain: 0.0003
