# expect: cloth.axis_i must be a non-zero direction
# at: 9:11
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
  axis_i: [0, 0, 0]
springs:
  structural: {stiffness: 180}
stepper:
  method: symplectic_euler
  dt: 0.01
  steps: 10
