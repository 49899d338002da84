# expect: observes 'effective_force', as input 'own' does; each input observes something else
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
    rules: rules/same_observation.yaml
