# expect: missing required key 'force' in forces/wind
# at: 16:9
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
forces:
  wind: {gust: {amplitude: 0.5, frequency: 1}}
