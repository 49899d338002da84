# expect: duplicate key 'dt' (first given at line 13); each key may appear once
# at: 15:3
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
  dt: 0.02
