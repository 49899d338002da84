# expect: stepper/method: string 'symplectic' is not allowed (did you mean 'symplectic_euler'?)
# at: 12:11
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: symplectic
  dt: 0.01
  steps: 10
