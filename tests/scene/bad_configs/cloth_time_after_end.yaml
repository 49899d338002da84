# expect: cloth time 0.5 is after the end of the run (0.1 s)
# at: 16:23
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
outputs:
  cloth_times: [0.05, 0.5]
