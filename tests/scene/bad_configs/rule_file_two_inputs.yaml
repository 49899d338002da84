# expect: need 'observe': a rule file with 2 inputs says what of each node the cloth controller feeds each one
# at: 16:12
format: fuzzycloth/scene
version: 1
cloth:
  grid: [4, 3]
  spacing: 0.1
  mass: 0.3
springs:
  structural: {stiffness: 180}
stepper:
  method: fuzzy
  dt: 0.01
  steps: 10
  controller:
    rules: rules/two_inputs.yaml
    input: effective_force
