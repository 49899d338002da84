# JSON Schema (draft 2020-12) of a fuzzycloth rule file, format version 1.
# Stage one of validation (form). Meaning (names, parameter order, coverage) is checked
# afterwards by fuzzycloth.fuzzy.rulefile.
$schema: https://json-schema.org/draft/2020-12/schema
type: object
additionalProperties: false
required: [format, version, inputs, outputs, rules]
properties:
  format: {const: fuzzycloth/rules, description: "always 'fuzzycloth/rules'"}
  version: {const: 1, description: "the format version, 1"}
  name: {type: string}
  description: {type: string}
  kind:
    x-enum-from: "fuzzycloth.fuzzy.operators:KINDS"
    description: "mamdani (the default: output terms are fuzzy sets), sugeno (constant or linear output terms), tsukamoto (monotonic output terms)"
  operators:
    type: object
    additionalProperties: false
    properties:
      and: {x-enum-from: "fuzzycloth.fuzzy.operators:AND_OPERATORS"}
      or: {x-enum-from: "fuzzycloth.fuzzy.operators:OR_OPERATORS"}
      implication: {x-enum-from: "fuzzycloth.fuzzy.operators:IMPLICATIONS", description: "how a rule's strength cuts its term (Mamdani)"}
      aggregation: {x-enum-from: "fuzzycloth.fuzzy.operators:AGGREGATIONS", description: "how the rules on one output are joined"}
  blocks:
    type: object
    description: "rule blocks after the first (fuzzylite's RuleBlock): each its own and/or and implication; a rule says 'block: NAME' (the others are in the first, with 'operators')"
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        and: {x-enum-from: "fuzzycloth.fuzzy.operators:AND_OPERATORS"}
        or: {x-enum-from: "fuzzycloth.fuzzy.operators:OR_OPERATORS"}
        implication: {x-enum-from: "fuzzycloth.fuzzy.operators:IMPLICATIONS"}
  inputs:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties: {$ref: "#/$defs/input"}
  outputs:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties: {$ref: "#/$defs/output"}
  rules:
    type: array
    minItems: 1
    items: {$ref: "#/$defs/rule"}
$defs:
  name:
    type: string
    pattern: "^[A-Za-z_][A-Za-z0-9_]*$"
    description: "a name of letters, digits and '_', not starting with a digit"
  number: {type: number}
  pair:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
    description: "[low, high]"
  terms:
    $ref: "#/$defs/term_map"
    minProperties: 1
  term_map:
    type: object
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [shape]
      if: {properties: {shape: {const: function}}}
      then: {required: [formula]}
      else: {required: [params]}
      properties:
        formula: {type: string, description: "shape function (fuzzylite's Function term): a formula of x, e.g. 'lt(x, 0.5) * 2 * x'; fuzzylite's functions and + - * / % ^"}
        title: {type: string, description: "the term's name as another tool's file spells it (any text); the key is the identifier rules use"}
        shape: {x-enum-from: "fuzzycloth.fuzzy.operators:TERM_SHAPES"}
        params:
          type: array
          items: {type: number}
          minItems: 1
  input_terms:
    $ref: "#/$defs/term_map"
    description: "an input may have no terms (fuzzylite reads such a file): no rule names it; a linear output term may use its value"
  family:
    type: object
    additionalProperties: false
    required: [labels, shape, span]
    properties:
      labels:
        type: array
        minItems: 2
        items: {$ref: "#/$defs/name"}
      shape: {x-enum-from: "fuzzycloth.fuzzy.membership:FAMILY_SHAPES"}
      span: {$ref: "#/$defs/pair"}
      plateau: {type: number, minimum: 0, maximum: 1}
      width: {type: number, exclusiveMinimum: 0}
      slope: {type: number, exclusiveMinimum: 0}
  input:
    type: object
    additionalProperties: false
    required: [universe]
    properties:
      description: {type: string}
      title: {type: string, description: "the variable's name as another tool's file spells it (any text); the key is the identifier rules and --input use"}
      universe: {$ref: "#/$defs/pair"}
      points: {type: integer, minimum: 2, maximum: 1000001}
      resolution: {type: number, exclusiveMinimum: 0}
      terms: {$ref: "#/$defs/input_terms"}
      family: {$ref: "#/$defs/family"}
      out_of_range: {enum: [clip, error]}
      unit:
        enum: [force_scale]
        description: "force_scale: the input is in units of the scene's force scale (m|g| + |wind| per node), not in newtons"
      observe:
        enum: [effective_force, neighbour_force, force_laplacian, velocity, strain]
        description: "what of each node a cloth controller feeds this input: its effective force (the default of a one-input file), its structural neighbours' mean effective force, the Laplacian of the effective force over them, its velocity, its strain"
  output:
    type: object
    additionalProperties: false
    required: [universe]
    properties:
      description: {type: string}
      title: {type: string, description: "the variable's name as another tool's file spells it (any text); the key is the identifier rules and --input use"}
      universe: {$ref: "#/$defs/pair"}
      points: {type: integer, minimum: 2, maximum: 1000001}
      resolution: {type: number, exclusiveMinimum: 0}
      terms: {$ref: "#/$defs/terms"}
      family: {$ref: "#/$defs/family"}
      defuzzify: {x-enum-from: "fuzzycloth.fuzzy.operators:OUTPUT_DEFUZZIFIERS"}
      kind:
        x-enum-from: "fuzzycloth.fuzzy.operators:KINDS"
        description: "this output's kind where it differs from the system's (fuzzylite's hybrid systems)"
      aggregation:
        x-enum-from: "fuzzycloth.fuzzy.operators:AGGREGATIONS"
        description: "this output's aggregation where it differs from the system's"
      lock_previous:
        type: boolean
        description: "where no rule fires, the previous row's value (fuzzylite's lock-previous; rules eval takes rows in order; a scene refuses it)"
      no_fire:
        anyOf: [{type: number}, {const: nan}]
        description: "the crisp output when no rule fires (nan: not a number there, as fuzzylite's 'default: nan')"
      unit:
        enum: [dt2_over_m]
        description: "dt2_over_m: the output is in units of dt^2/m per node times the input's unit, so output = input is symplectic Euler at every dt and mass"
  rule:
    type: [object, string]
    additionalProperties: false
    required: [if, then]
    properties:
      if: {type: string}
      then:
        type: [string, array]
        items: {type: string}
        minItems: 1
      weight: {type: number, exclusiveMinimum: 0, maximum: 1}
      name: {type: string}
      block: {$ref: "#/$defs/name", description: "the rule block (under 'blocks') whose operators it takes"}
