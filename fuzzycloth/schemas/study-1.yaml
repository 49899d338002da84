# JSON Schema (draft 2020-12) of a fuzzycloth study file, format version 1.
# Stage one of validation (form); stage two (meaning) is fuzzycloth.study.spec.
$schema: https://json-schema.org/draft/2020-12/schema
# keys a file may not hold, each with why and what to do instead (schema.check_form says it)
x-command-line-only:
  scheduler: "a file cannot choose the Dask scheduler a study runs on: a scheduler can run code in this
    process (Dask unpickles what it sends) and a file may come from anyone; remove this line and pass
    --scheduler tcp://HOST:PORT on the command line, for a cluster you control"
type: object
additionalProperties: false
required: [format, version, scene]
properties:
  format: {const: fuzzycloth/study}
  version: {const: 1}
  name: {type: string, pattern: "^(?!\\.+$)[A-Za-z0-9_.-]+$", maxLength: 200,
         description: "letters, digits, '_', '-', '.' (not only dots: the name is the default output folder)"}
  description: {type: string}
  scene:
    description: "the base scene (path relative to this file), or a list of them (an axis named 'scene')"
    oneOf:
      - {type: string}
      - {type: array, items: {type: string}, minItems: 1}
  set: {$ref: "#/$defs/overrides"}
  axes: {$ref: "#/$defs/axes"}
  groups:
    type: array
    minItems: 1
    description: "parts of the study, each crossed with the top-level axes; the study is their union"
    items:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name: {type: string}
        set: {$ref: "#/$defs/overrides"}
        axes: {$ref: "#/$defs/axes"}
  metrics:
    type: array
    minItems: 1
    items: {x-enum-from: "fuzzycloth.scene.record:METRICS"}   # the registry of record metrics
  report:
    type: object
    additionalProperties: false
    properties:
      kind: {x-enum-from: "fuzzycloth.study.spec:REPORT_KINDS"}
      title: {type: string}
      error: {x-enum-from: "fuzzycloth.scene.record:ERROR_METRICS"}
  workers: {type: integer, minimum: 1}
$defs:
  overrides:
    description: "fixed overrides: a mapping KEY.PATH: VALUE, or a list of KEY.PATH=VALUE strings"
    oneOf:
      - {type: object}
      - {type: array, items: {type: string}}
  axes:
    type: array
    items: {$ref: "#/$defs/axis"}
  range:
    type: object
    additionalProperties: false
    required: [from, to, num]
    properties:
      from: {type: number}
      to: {type: number}
      num: {type: integer, minimum: 1}
  axis:
    type: object
    additionalProperties: false
    description: "one of: key + values | key + linear | key + log | rules (a glob) | variants | zip"
    properties:
      name: {type: string}
      key:
        oneOf:
          - {type: string}
          - {type: array, items: {type: string}, minItems: 1}
      values: {type: array, minItems: 1}
      linear: {$ref: "#/$defs/range"}
      log: {$ref: "#/$defs/range"}
      rules: {type: string, description: "a glob of rule files, relative to this file"}
      variants:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [label]
          properties:
            label: {type: string}
            set: {$ref: "#/$defs/overrides"}
            rules: {type: string, description: "a glob of rule files: one variant per file ({rules} in the label)"}
      zip:
        type: array
        minItems: 2
        items: {$ref: "#/$defs/axis"}
