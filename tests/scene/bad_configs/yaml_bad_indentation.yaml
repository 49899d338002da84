# expect: YAML syntax error: while parsing a block mapping, expected <block end>, but found '<block mapping start>'
# at: 7:4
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
