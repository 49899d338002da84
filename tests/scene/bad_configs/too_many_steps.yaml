# expect: 100000000 steps is more than the 10000000 allowed
# at: 14:13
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
  dt: 1.0e-6
  duration: 100
