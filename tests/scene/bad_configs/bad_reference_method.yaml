# expect: reference/method: string 'DOP85' is not allowed (did you mean 'DOP853'?)
# at: 16:11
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
reference:
  method: DOP85
