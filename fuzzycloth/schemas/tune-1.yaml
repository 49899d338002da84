# JSON Schema (draft 2020-12) of a fuzzycloth tuning file, format version 1.
# Stage one of validation (form). `training` and `validation` are studies: their form is checked
# against study-1.yaml (without format/version/metrics/report). Meaning (names in the rule file,
# shapes that can be tuned, sampler and objectives that fit together) is fuzzycloth.tune.spec.
$schema: https://json-schema.org/draft/2020-12/schema
# keys a file may not hold, each with why and what to do instead (schema.check_form says it)
x-command-line-only:
  scheduler: "a file cannot choose the Dask scheduler a tuning runs on: a scheduler can run code in this
    process (Dask unpickles what it sends) and a file may come from anyone; remove this line and pass
    --scheduler tcp://HOST:PORT on the command line, for a cluster you control"
type: object
additionalProperties: false
required: [format, version, rules, free, training, objective]
properties:
  format: {const: fuzzycloth/tune, description: "always 'fuzzycloth/tune'"}
  version: {const: 1, description: "the format version, 1"}
  name: {type: string, pattern: "^(?!\\.+$)[A-Za-z0-9_.-]+$", maxLength: 200,
         description: "letters, digits, '_', '-', '.' (not only dots: the name is the default output folder)"}
  description: {type: string}
  rules: {type: string, description: "the starting rule file (path relative to this file)"}
  free:
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      terms:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/free_terms"}
      scales:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/free_scale"}
      consequents: {type: boolean, description: "each rule's output term is a free choice among the output's terms"}
  training: {type: object, description: "the training cases, written as a study (scene, set, axes, groups)"}
  validation: {type: object, description: "held-out cases, written as a study; never seen by the search"}
  objective: {$ref: "#/$defs/objective"}
  second: {$ref: "#/$defs/objective"}
  non_ok:
    type: object
    additionalProperties: false
    required: [penalty]
    properties:
      penalty: {type: number, exclusiveMinimum: 0, description: "the metric value a case counts with when its outcome is not ok (or its metric is missing)"}
      constraint: {type: boolean, description: "also mark a trial with any non-ok case infeasible (samplers tpe and nsga2)"}
  sampler:
    type: object
    additionalProperties: false
    properties:
      name: {x-enum-from: "fuzzycloth.tune.spec:SAMPLERS"}
      seed: {type: integer, minimum: 0}
      startup_trials: {type: integer, minimum: 0}
  budget:
    type: object
    additionalProperties: false
    properties:
      trials: {type: integer, minimum: 1, maximum: 100000}
      batch: {type: integer, minimum: 1, maximum: 1000, description: "trials evaluated together (default: the worker count)"}
  baselines:
    type: array
    items: {x-enum-from: "fuzzycloth.methods:TUNE_BASELINES"}
    description: "steppers run on the same cases for the report (default symplectic_euler, implicit_euler; symplectic_euler_x2 is symplectic Euler with two substeps per step)"
  goals:
    type: array
    description: "statements checked on the best design, reported met or not (they do not steer the search)"
    items: {$ref: "#/$defs/goal"}
$defs:
  goal:
    type: object
    additionalProperties: false
    required: [cases]
    properties:
      name: {type: string}
      cases: {enum: [training, validation]}
      where: {type: object, description: "only the cases with these labels, e.g. {scene: hanging_cloth}"}
      outcome: {const: ok, description: "every case is ok"}
      metric: {x-enum-from: "fuzzycloth.scene.record:GOAL_METRICS"}
      at_most: {x-enum-from: "fuzzycloth.methods:TUNE_BASELINES", description: "a baseline on the same cases"}
      factor: {type: number, exclusiveMinimum: 0, description: "metric <= factor x the baseline's (default 1)"}
      aggregate: {enum: [each, median, gmean], description: "each: case by case (default); median/gmean: over the cases"}
  name:
    type: string
    pattern: "^[A-Za-z_][A-Za-z0-9_]*$"
  factor_range:
    type: array
    items: {type: number, exclusiveMinimum: 0}
    minItems: 2
    maxItems: 2
    description: "[low, high] factors on the starting value, searched in log scale"
  free_terms:
    type: object
    additionalProperties: false
    required: [variable]
    properties:
      variable: {$ref: "#/$defs/name"}
      terms:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/name"}
        description: "the terms whose parameters are free (default: all of the variable's terms)"
      range: {$ref: "#/$defs/factor_range"}
      symmetric: {type: boolean, description: "mirror the breakpoints about the one nearest the universe's middle"}
      points: {type: integer, minimum: 2, maximum: 1000001, description: "universe points of this variable in the trial files"}
  free_scale:
    type: object
    additionalProperties: false
    required: [variable]
    properties:
      variable: {$ref: "#/$defs/name"}
      range: {$ref: "#/$defs/factor_range"}
      with: {$ref: "#/$defs/name", description: "another variable scaled by the same factor (e.g. input and output together)"}
  objective:
    type: object
    additionalProperties: false
    required: [metric]
    properties:
      metric: {x-enum-from: "fuzzycloth.scene.record:OBJECTIVE_METRICS"}
      aggregate: {enum: [gmean, mean, median, max, min, max_ok, share_ok]}
      direction: {enum: [minimize, maximize]}
