# expect: a list in brackets [...] is not closed, or lacks a ',' between items: add the ']' or the ',' (it opens on line 7
# at: 8:10
format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
