# expect: probes/quantities/1: string 'strain' is not allowed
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
probes:
  nodes: [[1, 1]]
  quantities: [position, strain]
