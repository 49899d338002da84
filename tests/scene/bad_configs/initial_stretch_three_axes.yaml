# expect: initial/stretch must have exactly 2 items
# at: 16:12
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
initial:
  stretch: [2, 1, 1]
