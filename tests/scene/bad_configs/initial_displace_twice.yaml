# expect: node [1, 1] is displaced twice (also initial.displace[0])
# at: 18:7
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
    - {node: [1, 1], by: [0.01, 0, 0]}
