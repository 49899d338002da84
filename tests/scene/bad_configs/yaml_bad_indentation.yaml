# expect: this line is indented 1 space more than `grid:` on the line above (line 6), which already has its value; indent it less, to column 3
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
