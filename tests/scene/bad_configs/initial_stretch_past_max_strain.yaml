# expect: initial.stretch 7 starts the springs at strain 6, at or past stepper.max_strain 5
# at: 17:12
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: symplectic_euler
  dt: 0.01
  steps: 10
  max_strain: 5
initial:
  stretch: 7
