# expect: YAML tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed
# at: 5:7
format: fuzzycloth/rules
version: 1
name: !!python/object/apply:os.system ["echo fuzzycloth-tag-executed"]
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
