# expect: missing required key 'by' in initial/displace/0
# at: 17:7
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
    - {node: [1, 1]}
