# expect: cloth.axis_i and cloth.axis_j must not be parallel
# at: 10:11
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
  axis_i: [1, 0, 0]
  axis_j: [-2, 0, 0]
springs:
  structural: {stiffness: 180}
stepper:
  method: symplectic_euler
  dt: 0.01
  steps: 10
