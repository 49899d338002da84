# expect: probe node [0, 3] is outside the 4 x 3 grid
# at: 16:19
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
probes:
  nodes: [[1, 1], [0, 3]]
