# expect: cloth/grid must have exactly 2 items ([rows, cols]: nodes along i and along j), got 3
# at: 6:9
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3, 2]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: symplectic_euler
  dt: 0.01
  steps: 10
