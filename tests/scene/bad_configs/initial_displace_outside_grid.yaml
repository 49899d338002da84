# expect: displaced node [4, 0] is outside the 4 x 3 grid
# at: 18:14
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
  displace:
    - {node: [1, 1], by: [0, 0, 0.01]}
    - {node: [4, 0], by: [0, 0, 0.01]}
