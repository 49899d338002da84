# expect: 'terms' is indented as an entry of inputs, where it is read as a name; if it belongs to 'effective_force' above (line 14), indent it (and the lines under it) one level more, to column 5
# at: 17:3
# The paper's fuzzy system, exactly as its Tables 3 and 4 and Fig. 6 give it:
# one input (the "effective force" of one component), one output (the displacement of
# that component in one step), seven triangular terms each, rule k maps term k to term k.
format: fuzzycloth/rules
version: 1
name: paper
description: >
  Seven-rule Mamdani system of the seed paper (Tables 3-4, Fig. 6). The operating range
  of the input is -27..27 and of the output -0.009..0.009; the universes reach +-36 and
  +-0.012 so that the outer triangles are whole. Slope 0.009/27 = dt^2/m at dt=0.01, m=0.3.
inputs:
  effective_force:
    universe: [-36, 36]
    resolution: 0.01
  terms:
      NB: {shape: trimf, params: [-36, -27, -18]}
      NM: {shape: trimf, params: [-27, -18, -9]}
      NS: {shape: trimf, params: [-18, -9, 0]}
      ZE: {shape: trimf, params: [-9, 0, 9]}
      PS: {shape: trimf, params: [0, 9, 18]}
      PM: {shape: trimf, params: [9, 18, 27]}
      PB: {shape: trimf, params: [18, 27, 36]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    resolution: 1.0e-5
    defuzzify: centroid         # the paper does not name the method; centroid is the usual one
    # At exactly +-36 (the universe's ends, where inputs beyond it are clipped to) the outer
    # triangles are zero and no rule fires; the paper does not say what happens then.
    # We declare the displacement 0 there (the mass point stops), which matches the paper's
    # remark that above dt ~ 0.033 the animation "stops".
    no_fire: 0.0
    terms:                      # Table 4
      NB: {shape: trimf, params: [-0.012, -0.009, -0.005999]}
      NM: {shape: trimf, params: [-0.009, -0.005999, -0.003001]}
      NS: {shape: trimf, params: [-0.005999, -0.003001, 0]}
      ZE: {shape: trimf, params: [-0.003001, 0, 0.003001]}
      PS: {shape: trimf, params: [0, 0.003001, 0.005999]}
      PM: {shape: trimf, params: [0.003001, 0.005999, 0.009]}
      PB: {shape: trimf, params: [0.005999, 0.009, 0.01201]}
rules:                          # Fig. 6
  - if effective_force is NB then displacement is NB
  - if effective_force is NM then displacement is NM
  - if effective_force is NS then displacement is NS
  - if effective_force is ZE then displacement is ZE
  - if effective_force is PS then displacement is PS
  - if effective_force is PM then displacement is PM
  - if effective_force is PB then displacement is PB
