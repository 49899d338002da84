# expect: node [0, 0] is pinned twice (also pins[0])
# at: 17:5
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
pins:
  - {node: [0, 0]}
  - {corner: top_left}
