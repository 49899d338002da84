# expect: (did you mean 'fuzzycloth/scene'?)
# at: 3:9
format: fuzzycloth/scenes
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
