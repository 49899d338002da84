# expect: YAML tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed
# at: 5:7
format: fuzzycloth/scene
version: 1
name: !!python/object/apply:os.system ["echo hacked > /dev/null"]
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
