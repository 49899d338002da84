"""fuzzycloth: fuzzy systems as validated rule files (compiled to scikit-fuzzy), a
mass-spring cloth plant, and the connection between a controller and the plant.

Packages: `fuzzycloth.fuzzy` (rule files, skfuzzy compiler, evaluator; knows nothing of
cloth), `fuzzycloth.plant` (mass-spring cloth; knows nothing of skfuzzy),
`fuzzycloth.control` (the controller contract and the stepper that connects a controller
to the plant), `fuzzycloth.scene` (scene configs and runs).
"""
__version__ = "0.1.0"
