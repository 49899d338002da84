# note: stepper.controller ignored: method 'forward_euler' takes no controller
# at: 15:3
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: forward_euler
  dt: 0.01
  steps: 10
  controller: {gain: 0.001}
