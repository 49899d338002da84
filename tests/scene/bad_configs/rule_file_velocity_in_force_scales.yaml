# expect: observes 'velocity' (in m/s), which is not a force: 'unit: force_scale' applies to the force observations only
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
    rules: rules/velocity_in_force_scales.yaml
