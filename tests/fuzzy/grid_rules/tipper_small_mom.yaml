# tipper_small.yaml with mom: its output jumps between plateaus along curves of the input
# plane, which a bilinear grid cannot follow (tests/fuzzy/test_grid.py: refused).
format: fuzzycloth/rules
version: 1
name: tipper_small_mom
operators: {and: product, or: probsum}
inputs:
  service:
    universe: [0, 10]
    points: 101
    terms:
      poor: {shape: gaussmf, params: [0, 1.5]}
      good: {shape: gaussmf, params: [5, 1.5]}
      excellent: {shape: gaussmf, params: [10, 1.5]}
  food:
    universe: [0, 10]
    points: 101
    terms:
      rancid: {shape: trapmf, params: [0, 0, 1, 3]}
      delicious: {shape: trapmf, params: [7, 9, 10, 10]}
outputs:
  tip:
    universe: [0, 30]
    points: 301
    defuzzify: mom
    terms:
      cheap: {shape: trimf, params: [0, 5, 10]}
      average: {shape: trimf, params: [10, 15, 20]}
      generous: {shape: trimf, params: [20, 25, 30]}
rules:
  - if service is poor or food is rancid then tip is cheap
  - if service is good then tip is average
  - if service is excellent or food is delicious then tip is generous
