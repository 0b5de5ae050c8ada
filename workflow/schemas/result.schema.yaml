$schema: "https://json-schema.org/draft/2020-12/schema"
title: Scene record (results/<campaign>/<solver>/<scene>/result.json)
description: >
  One scene's record, written by analysis.campaign.execute_scene and checked by
  analysis.campaign.records.inspect_record every time it is read.  The physics part is every
  top-level key except provenance and physics_sha256; physics_sha256 is the SHA-256 of its
  canonical JSON (sorted keys, no spaces).  A record that does not match is moved aside and
  recomputed.
type: object
additionalProperties: false
required: [record, status, campaign, scene_id, label, scene, result, error, physics_sha256, provenance]

$defs:
  numbers:
    type: array
    items: {type: number}
  number_or_null: {type: [number, "null"]}

properties:
  record: {const: "granular-ripples.result/2"}
  status: {enum: [ok, failed]}
  campaign: {type: string}
  scene_id: {type: string, minLength: 1}
  label: {type: string}
  scene:
    type: object
    required: [N, omega, a, e, e_wall, solver, transient, measure, samples_per_period, seed]
    properties:
      N: {type: integer, minimum: 1}
      solver: {enum: [reference, lammps]}
  result: {type: ["object", "null"]}
  error: {type: ["object", "null"]}
  physics_sha256: {type: string, pattern: '^[0-9a-f]{64}\Z'}
  provenance:
    type: object
    required: [attempt, git_revision, host, started_at, finished_at, wall_seconds, cpu_seconds, timing]
    properties:
      attempt: {type: integer, minimum: 1}
      git_revision: {type: ["string", "null"]}
      git_dirty: {type: ["boolean", "null"]}
      host: {type: string}
      pid: {type: integer}
      started_at: {type: string}
      finished_at: {type: string}
      wall_seconds: {type: number, minimum: 0}
      cpu_seconds: {type: number, minimum: 0}
      failure_id: {type: string}
      traceback: {type: ["string", "null"]}
      timing: {type: object}
      code:
        type: object
        description: "the code that made the record (analysis.codehash; optional: older records carry none)"
        required: [scope, hash]
        properties:
          scope: {type: string}
          hash: {type: ["string", "null"]}

allOf:
  - if: {properties: {status: {const: ok}}}
    then:
      properties:
        error: {type: "null"}
        result:
          type: object
          required: [beta, beta_err, beta_stat_err, beta_total_err, lambda, lambda_err, zbar, sigma,
                     zbar_err, sigma_err, regime, events, n_samples, method, solver]
          properties:
            beta: {$ref: "#/$defs/number_or_null"}
            beta_err: {$ref: "#/$defs/number_or_null"}
            beta_stat_err: {$ref: "#/$defs/number_or_null"}
            beta_total_err: {$ref: "#/$defs/number_or_null"}
            beta_total_dof: {$ref: "#/$defs/number_or_null", description: "degrees of freedom of beta_total_err (Welch–Satterthwaite, analysis.stats; optional: older records mean 9)"}
            lambda: {$ref: "#/$defs/number_or_null"}
            lambda_err: {$ref: "#/$defs/number_or_null"}
            lambda_status: {type: string, description: "why lambda is or is not a number (analysis.beta.wavelength)"}
            zbar: {$ref: "#/$defs/numbers"}
            sigma: {$ref: "#/$defs/numbers"}
            zbar_err: {$ref: "#/$defs/numbers"}
            sigma_err: {$ref: "#/$defs/numbers"}
            regime: {enum: [T, 2T, 4T, irregular]}
            events: {type: integer, minimum: 0}
            n_samples: {type: integer, minimum: 1}
            method: {type: string}
            solver: {enum: [reference, lammps]}
  - if: {properties: {status: {const: failed}}}
    then:
      properties:
        result: {type: "null"}
        error:
          type: object
          required: [type, message]
          properties:
            type: {type: string}
            message: {type: string}
        provenance: {required: [failure_id]}
