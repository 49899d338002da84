# note: stepper.controller.rules ignored: the linear controller takes gain (default dt^2/m)
# at: 15:16
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: linear
  dt: 0.01
  steps: 10
  controller: {rules: ../../../rules/paper.yaml}
