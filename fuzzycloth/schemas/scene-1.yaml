# JSON Schema (draft 2020-12) of a fuzzycloth scene config, format version 1.
# Stage one of validation (form); stage two (meaning) is fuzzycloth.scene.config.
$schema: https://json-schema.org/draft/2020-12/schema
type: object
additionalProperties: false
required: [format, version, cloth, springs, stepper]
properties:
  format: {const: fuzzycloth/scene}
  version: {const: 1}
  name: {type: string}
  description: {type: string}
  cloth:
    type: object
    additionalProperties: false
    required: [grid, spacing, mass]
    properties:
      grid:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        maxItems: 2
        description: "[rows, cols]: nodes along i and along j"
      spacing: {type: number, exclusiveMinimum: 0}
      mass: {type: number, exclusiveMinimum: 0, description: "mass of each node"}
      heavy_nodes:
        type: array
        description: "nodes whose mass is not cloth.mass: [{node: [i, j], mass: M}, ...]"
        items:
          type: object
          additionalProperties: false
          required: [node, mass]
          properties:
            node: {$ref: "#/$defs/index"}
            mass: {type: number, exclusiveMinimum: 0}
      origin: {$ref: "#/$defs/vec3"}
      axis_i: {$ref: "#/$defs/vec3"}
      axis_j: {$ref: "#/$defs/vec3"}
  springs:
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      structural: {$ref: "#/$defs/family"}
      shear: {$ref: "#/$defs/family"}
      bend: {$ref: "#/$defs/family"}
  forces:
    type: object
    additionalProperties: false
    properties:
      gravity: {$ref: "#/$defs/vec3"}
      damping: {type: number, minimum: 0, description: "C_d of F = -C_d v"}
      wind:
        type: object
        additionalProperties: false
        required: [force]
        properties:
          force: {$ref: "#/$defs/vec3"}
          gust:
            type: object
            additionalProperties: false
            required: [amplitude, frequency]
            properties:
              amplitude: {type: number, minimum: 0}
              frequency: {type: number, minimum: 0}
  pins:
    type: array
    description: "nodes held fixed, where the initial shape puts them (see initial), until release_at (default: the whole run)"
    items:
      type: object
      additionalProperties: false
      properties:
        node: {$ref: "#/$defs/index"}
        corner: {enum: [top_left, top_right, bottom_left, bottom_right]}
        release_at: {type: number, minimum: 0}
  initial:
    type: object
    additionalProperties: false
    description: >-
      where the run starts (default: at rest in the rest shape). Positions: the rest grid
      stretched by 'stretch' about the centroid of the nodes pinned at t = 0 (the centre of
      the grid when none is), then each 'displace' entry added to its node; rest lengths stay
      those of the unstretched grid, so the springs start stretched by stretch - 1. Velocity:
      'velocity' on every node free at t = 0. Pinned nodes start at rest and are held where
      this initial shape puts them.
    properties:
      stretch:
        type: [number, array]
        exclusiveMinimum: 0
        items: {type: number, exclusiveMinimum: 0}
        minItems: 2
        maxItems: 2
        description: "s (both axes) or [s_i, s_j]: factor on the rest spacing along axis_i and axis_j; 2 = twice the rest length"
      velocity:
        $ref: "#/$defs/vec3"
        description: "[vx, vy, vz] of every free node at t = 0"
      displace:
        type: array
        items:
          type: object
          additionalProperties: false
          required: [node, by]
          properties:
            node: {$ref: "#/$defs/index"}
            by: {$ref: "#/$defs/vec3"}
  stepper:
    type: object
    additionalProperties: false
    required: [method, dt]
    properties:
      method: {x-enum-from: "fuzzycloth.methods:NAMES"}   # the registry of stepping methods
      dt: {type: number, exclusiveMinimum: 0}
      duration: {type: number, exclusiveMinimum: 0}
      steps: {type: integer, minimum: 1}
      substeps: {type: integer, minimum: 1, description: "plant steps of dt / substeps per step of dt (plant methods)"}
      max_strain: {type: number, exclusiveMinimum: 0, description: "a run whose strain passes this has diverged"}
      controller:
        type: object
        additionalProperties: false
        properties:
          rules: {type: string, description: "path of a rule file, relative to this config (given with --set: relative to the current folder)"}
          input: {type: string}
          output: {type: string}
          input_scale: {type: number, exclusiveMinimum: 0, description: "observation x this -> rule input"}
          output_scale: {type: number, exclusiveMinimum: 0, description: "rule output x this -> displacement"}
          gain: {type: number, exclusiveMinimum: 0, description: "linear controller gain, default dt^2/m"}
  probes:
    type: object
    additionalProperties: false
    properties:
      nodes:
        type: array
        items: {$ref: "#/$defs/index"}
      quantities:
        type: array
        items: {enum: [position, velocity, displacement, force, effective_force]}
  reference:
    type: object
    additionalProperties: false
    required: [method]
    properties:
      method: {enum: [DOP853, Radau, RK45, none]}
      rtol: {type: number, exclusiveMinimum: 0}
      atol: {type: number, exclusiveMinimum: 0}
  outputs:
    type: object
    additionalProperties: false
    properties:
      plots:
        type: array
        items: {enum: [probes, energy, strain, cloth]}
      cloth_times:
        type: array
        items: {type: number, minimum: 0}
      animate: {type: boolean}
      record_every: {type: integer, minimum: 1}
$defs:
  vec3:
    type: array
    items: {type: number}
    minItems: 3
    maxItems: 3
    description: "[x, y, z]"
  index:
    type: array
    items: {type: integer}
    minItems: 2
    maxItems: 2
    description: "[i, j] grid index"
  family:
    type: object
    additionalProperties: false
    required: [stiffness]
    properties:
      stiffness: {type: number, minimum: 0}
      damping: {type: number, minimum: 0}
