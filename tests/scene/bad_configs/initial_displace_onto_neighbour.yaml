# expect: this displacement puts node [1, 1] on node [1, 2]
# at: 17:26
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
    - {node: [1, 1], by: [0.1, 0, 0]}
