# expect: YAML syntax error: while parsing a flow sequence, expected ',' or ']', but got ':'
# at: 8:10
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
