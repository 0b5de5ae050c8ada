$schema: "https://json-schema.org/draft/2020-12/schema"
title: Campaign config
description: >
  A campaign of scenes (config.yaml).  Structure and types are checked here;
  every expanded scene is then checked by analysis.scene.Scene.from_dict, which
  owns the physical ranges.  Unknown keys are errors everywhere.
type: object
additionalProperties: false
required: [campaign, grids]

$defs:
  layer3d_cell:
    type: object
    additionalProperties: false
    properties:
      id: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_.-]*\Z', maxLength: 100, description: "the cell's folder under results/<name>/cells/"}
      Lx: {type: number, minimum: 2, maximum: 10000, description: "box side L_x (d)"}
      Ly: {type: number, minimum: 2, maximum: 10000, description: "box side L_y (d)"}
      depth: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "beads per unit plate area (d⁻²); Bizon: 6.0"}
      polydispersity: {type: number, minimum: 0, maximum: 0.2}
      omega: {type: number, exclusiveMinimum: 0, maximum: 1000}
      a: {type: number, exclusiveMinimum: 0, maximum: 1000}
      e: {type: number, exclusiveMinimum: 0, maximum: 1}
      e_wall: {type: number, exclusiveMinimum: 0, maximum: 1}
      mu: {type: number, minimum: 0, maximum: 10, description: "Coulomb friction (0: no friction effect at all)"}
      impact_law: {oneOf: [{type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}, {type: "null"}], description: "e at v = √(g d) of the speed-dependent restitution; null: constant e, e_wall"}
      box_walls: {type: boolean, description: "side walls instead of periodic sides"}
      transient: {type: integer, minimum: 0, maximum: 100000}
      measure: {type: integer, minimum: 1, maximum: 100000}
      samples_per_period: {type: integer, minimum: 8, maximum: 400}
      seed: {type: integer, minimum: 0, maximum: 2147483647}
      kn: {type: number, minimum: 1, maximum: 1.0e+10}
      dt_fraction: {type: number, minimum: 1, maximum: 100000}
      nprocs: {type: integer, minimum: 1, maximum: 4096, description: "MPI ranks per cell"}
  number: {type: number}
  range:
    description: "a range {start, stop, num} (inclusive linspace) or {start, stop, step}"
    type: object
    additionalProperties: false
    required: [start, stop]
    properties:
      start: {type: number}
      stop: {type: number}
      num: {type: integer, minimum: 1, maximum: 100000}
      step: {type: number, exclusiveMinimum: 0}
    oneOf:
      - required: [num]
      - required: [step]
  num_values:
    description: "a number, a non-empty list of numbers, or a range {start, stop, num|step}"
    oneOf:
      - {type: number}
      - {type: array, minItems: 1, items: {type: number}}
      - {$ref: "#/$defs/range"}
  int_values:
    description: "an integer, a non-empty list of integers, or a range {start, stop, num|step}"
    oneOf:
      - {type: integer}
      - {type: array, minItems: 1, items: {type: integer}}
      - {$ref: "#/$defs/range"}
  effect:
    description: "an effect name, or a mapping {name: ..., <parameter>: ...} (see analysis/effects.py)"
    oneOf:
      - {type: string}
      - {type: object, required: [name], properties: {name: {type: string}}}

  # ---------------------------------------------------------------- one scene
  reference_settings:
    description: "settings of the event-driven reference solver (analysis.scene.ReferenceSettings)"
    type: object
    additionalProperties: false
    properties:
      method: {enum: [exact, stepped], description: "exact (event-driven) or stepped (the paper's fixed-dt scheme)"}
      regularization: {enum: [tc, cluster, none], description: "tc, cluster or none"}
      tc: {type: number, minimum: 0, maximum: 1, description: "TC-model time, a number in [0, 1]"}
      v_stick: {type: number, minimum: 0, maximum: 1, description: "cluster threshold speed, a number in [0, 1]"}
      dt: {type: number, exclusiveMinimum: 0, maximum: 0.1, description: "stepped-method time step, a number in (0, 0.1]"}
      max_events_per_period: {type: integer, minimum: 1, description: "event budget per period, an integer >= 1"}
  lammps_settings:
    description: "settings of the LAMMPS soft-sphere solver (analysis.scene.LammpsSettings)"
    type: object
    additionalProperties: false
    properties:
      normal: {enum: [hooke, hertz], description: "hooke or hertz"}
      kn: {type: number, minimum: 1, maximum: 1.0e+10, description: "normal stiffness, a number in [1, 1e10]"}
      dt_fraction: {type: number, minimum: 1, maximum: 100000, description: "dt = (two-body contact time) / dt_fraction, a number in [1, 1e5]"}
      max_overlap: {type: number, exclusiveMinimum: 0, maximum: 1, description: "largest overlap (fraction of d), a number in (0, 1]"}
      nprocs: {type: integer, minimum: 1, maximum: 4096, description: "MPI ranks, an integer in [1, 4096]"}

  scene:
    description: "scene fields (analysis.scene.Scene)"
    type: object
    additionalProperties: false
    properties:
      geometry: {enum: [column1d, quasi2d], description: "column1d or quasi2d"}
      N: {type: integer, minimum: 1, description: "number of beads, an integer (>= 6 for column1d)"}
      omega: {type: number, exclusiveMinimum: 0, description: "plate angular frequency (units sqrt(g/d)), a number > 0"}
      a: {type: number, minimum: 0, description: "plate amplitude (units d), a number >= 0"}
      e: {type: number, minimum: 0, maximum: 1, description: "bead-bead restitution, a number in [0, 1]"}
      e_wall: {type: number, minimum: 0, maximum: 1, description: "bead-plate restitution e', a number in [0, 1]"}
      plate_law: {enum: [sin, one_minus_cos], description: "sin or one_minus_cos"}
      transient: {type: number, minimum: 0, description: "periods discarded before measuring, a number >= 0"}
      measure: {type: number, exclusiveMinimum: 0, description: "periods measured, a number > 0"}
      samples_per_period: {type: integer, minimum: 1, description: "samples per period, an integer >= 1"}
      seed: {type: integer, minimum: 0, maximum: 2147483647, description: "random seed, an integer in [0, 2^31-1]"}
      length: {type: number, minimum: 2, description: "geometry layer3d only (run by snakemake layer3d, not by campaigns): box side L_y (d)"}
      depth: {type: number, exclusiveMinimum: 0, description: "geometry layer3d only: beads per unit plate area (d⁻²)"}
      polydispersity: {type: number, minimum: 0, maximum: 0.2, description: "geometry layer3d only: relative standard deviation of the diameters"}
      initial: {enum: [touching, random], description: "touching or random"}
      initial_gap: {type: number, minimum: 0, description: "largest random initial gap (units d), a number >= 0"}
      width: {type: number, minimum: 2, description: "quasi2d cell width (units d), a number >= 2"}
      solver: {enum: [reference, lammps], description: "reference or lammps"}
      reference: {$ref: "#/$defs/reference_settings"}
      lammps: {$ref: "#/$defs/lammps_settings"}
      effects:
        description: "a list of effects (names or mappings); default: the geometry's minimal set"
        type: array
        items: {$ref: "#/$defs/effect"}

  rule_resources:
    description: "resources of one solver rule"
    type: object
    additionalProperties: false
    properties:
      mem_mb: {type: integer, minimum: 100, description: "memory per job in MB, an integer >= 100"}
      runtime: {type: integer, minimum: 1, description: "wall-time limit per job in minutes, an integer >= 1"}

  batch_settings:
    description: "batching of one solver's scenes"
    type: object
    additionalProperties: false
    required: [max_scenes]
    properties:
      max_scenes: {type: integer, minimum: 1, maximum: 100000, description: "most scenes in one batch job, an integer in [1, 100000] (1: one job per scene)"}

  # ---------------------------------------------------------------- one grid
  band:
    description: "bounds {min: number, max: number} (inclusive; either may be left out)"
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      min: {type: number}
      max: {type: number}
  str_values:
    description: "a string or a non-empty list of strings"
    oneOf:
      - {type: string}
      - {type: array, minItems: 1, items: {type: string}}
  grid:
    description: >
      one grid: a name, what it is used for, and columns; it expands to the
      Cartesian product of its columns (times its explicit points)
    type: object
    additionalProperties: false
    required: [name]
    properties:
      name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', description: "grid name: letters, digits, '_' and '-'"}
      description: {type: string}
      use:
        description: "what the grid feeds: a list of maps, atlas, crosscheck"
        type: array
        items: {enum: [maps, atlas, crosscheck]}
      points:
        description: "explicit points: a non-empty list of mappings column -> value"
        type: array
        minItems: 1
        items: {type: object}
      where:
        description: "a band the grid's points must lie in: {Gamma: {min, max}, a_omega: {min, max}} (Gamma = a omega^2, a_omega = a omega; bounds inclusive, either may be left out)"
        type: object
        additionalProperties: false
        minProperties: 1
        properties:
          Gamma: {$ref: "#/$defs/band"}
          a_omega: {$ref: "#/$defs/band"}
      geometry: {$ref: "#/$defs/str_values"}
      N: {$ref: "#/$defs/int_values"}
      omega: {$ref: "#/$defs/num_values"}
      a: {$ref: "#/$defs/num_values"}
      e: {$ref: "#/$defs/num_values"}
      e_wall:
        description: "a number, a list of numbers, a range, or 'e' (e' equal to e)"
        oneOf:
          - {const: e}
          - {$ref: "#/$defs/num_values"}
      plate_law: {$ref: "#/$defs/str_values"}
      transient: {$ref: "#/$defs/num_values"}
      measure: {$ref: "#/$defs/num_values"}
      samples_per_period: {$ref: "#/$defs/int_values"}
      seed: {$ref: "#/$defs/int_values"}
      initial: {$ref: "#/$defs/str_values"}
      initial_gap: {$ref: "#/$defs/num_values"}
      width: {$ref: "#/$defs/num_values"}
      solver: {$ref: "#/$defs/str_values"}
      reference_method: {$ref: "#/$defs/str_values"}
      reference_regularization: {$ref: "#/$defs/str_values"}
      reference_tc: {$ref: "#/$defs/num_values"}
      reference_v_stick: {$ref: "#/$defs/num_values"}
      reference_dt: {$ref: "#/$defs/num_values"}
      reference_max_events_per_period: {$ref: "#/$defs/int_values"}
      lammps_normal: {$ref: "#/$defs/str_values"}
      lammps_kn: {$ref: "#/$defs/num_values"}
      lammps_dt_fraction: {$ref: "#/$defs/num_values"}
      lammps_max_overlap: {$ref: "#/$defs/num_values"}
      lammps_nprocs: {$ref: "#/$defs/int_values"}

properties:
  campaign:
    type: string
    pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z'
    description: "campaign name (letters, digits, '_' and '-'); results go to results/<campaign>/"
  description:
    type: string
    description: "free text shown in the report"
  base:
    description: "the scene every row starts from; a key left out (or the whole of base) takes analysis.scene.Scene's default"
    $ref: "#/$defs/scene"
    default: {}
  grids:
    description: "a non-empty list of grids"
    type: array
    minItems: 1
    items: {$ref: "#/$defs/grid"}
  trajectories:
    description: "points whose zᵢ(t) is plotted (paper Fig. 3): a list of mappings column -> value, with an optional label"
    type: array
    items: {type: object}
    default: []
  retry_failed:
    type: boolean
    description: "true or false: re-run failed scenes (and trajectories) when the workflow starts again"
    default: true
  keep_lammps_files:
    type: boolean
    description: "true or false: keep each LAMMPS scene's input, log and dump in its folder"
    default: false
  confirm_cpu_hours:
    type: number
    exclusiveMinimum: 0
    maximum: 1.0e+9
    description: "a run whose scenes still to compute are estimated (the batch model) at more CPU hours than this is refused before it starts; raise it to confirm a bigger campaign (--config confirm_cpu_hours=N)"
    default: 24
  resources:
    description: "per-job resources for the scheduler (minutes and MB); a batch job gets at least these, more when its cost estimate asks for it"
    type: object
    additionalProperties: false
    default: {}
    properties:
      reference: {$ref: "#/$defs/rule_resources", default: {mem_mb: 1000, runtime: 30}}
      lammps: {$ref: "#/$defs/rule_resources", default: {mem_mb: 2000, runtime: 120}}
  batching:
    description: >
      scenes per job: each solver's scenes are cut into batches of about target_seconds of
      estimated wall time (cluster_target_seconds when Snakemake submits to a cluster), at most
      max_scenes each; one job runs one batch in one process (analysis/campaign/batches.py)
    type: object
    additionalProperties: false
    default: {}
    properties:
      target_seconds: {type: number, exclusiveMinimum: 0, maximum: 86400, default: 30, description: "estimated wall time of one batch job on a local run, seconds, a number in (0, 86400]"}
      cluster: {type: boolean, default: false, description: "true or false: aim at cluster_target_seconds (the SLURM profile sets it)"}
      cluster_target_seconds: {type: number, exclusiveMinimum: 0, maximum: 86400, default: 240, description: "estimated wall time of one batch job on a cluster executor (SLURM), seconds, a number in (0, 86400]"}
      reference: {$ref: "#/$defs/batch_settings", default: {max_scenes: 2000}}
      lammps: {$ref: "#/$defs/batch_settings", default: {max_scenes: 1}}
  limits:
    description: "limits checked for every scene before any job starts (analysis/checks.py)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      memory_gb: {type: number, exclusiveMinimum: 0, default: 16, description: "largest estimated memory of one scene in GB (1e9 bytes), a number > 0"}
  figures:
    description: "settings of the figures"
    type: object
    additionalProperties: false
    default: {}
    properties:
      trajectories:
        type: object
        additionalProperties: false
        default: {periods: 4, samples_per_period: 100}
        properties:
          periods: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "periods plotted, a number in (0, 1000]"}
          samples_per_period: {type: integer, minimum: 2, maximum: 10000, description: "samples per period, an integer in [2, 10000]"}
      maxima:
        type: object
        additionalProperties: false
        properties:
          size: {type: integer, minimum: 3, maximum: 9, description: "neighbourhood size (odd integer, 3..9) of the maximum filter"}
          n_sigma: {type: number, minimum: 0, maximum: 10, description: "a maximum must exceed each neighbour by n_sigma combined error bars, a number in [0, 10]"}
          include_edge: {type: boolean, description: "true or false: keep maxima on the edge of the grid"}
      lambda:
        type: object
        additionalProperties: false
        properties:
          min_points: {type: integer, minimum: 2, description: "fewest points for a least-squares line, an integer >= 2"}
      atlas:
        type: object
        additionalProperties: false
        properties:
          solid_gap: {type: number, minimum: 0, maximum: 10, description: "largest mean gap (units d) between two beads of the solid-like part, a number in [0, 10]"}
          dilated_gap: {type: number, minimum: 0, maximum: 100, description: "smallest mean gap (units d) of a dilated upper part, a number in [0, 100]"}
          min_solid: {type: integer, minimum: 2, description: "fewest beads in the solid-like lower part, an integer >= 2"}
          skip_bottom: {type: integer, minimum: 0, maximum: 10, description: "lowest beads left out (kicked by the plate), an integer in [0, 10]"}
  quasi2d:
    description: >
      the quasi-2D vertical cell campaign (issue 8), run by `snakemake quasi2d`
      (workflow/rules/quasi2d.smk, analysis/cells/quasi2d/)
    type: object
    additionalProperties: false
    properties:
      name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', description: "results folder under results/"}
      N: {type: integer, minimum: 2, description: "layers of beads"}
      width: {type: number, exclusiveMinimum: 0, description: "cell width W (units d)"}
      seed: {type: integer, minimum: 0, description: "seed of the packing's jitter (recorded in each result)"}
      transient: {type: number, minimum: 0, description: "periods discarded"}
      measure: {type: number, exclusiveMinimum: 0, description: "periods measured"}
      samples_per_period: {type: integer, minimum: 1}
      kn: {type: number, exclusiveMinimum: 0, description: "normal stiffness"}
      dt_fraction: {type: number, minimum: 1, description: "dt = (two-body contact time) / dt_fraction"}
      nprocs: {type: integer, minimum: 1, description: "MPI ranks per cell"}
      e: {type: number, minimum: 0, maximum: 1}
      e_wall: {type: number, minimum: 0, maximum: 1}
      runtime: {type: number, exclusiveMinimum: 0, description: "minutes per cell job"}
      mem_mb: {type: number, exclusiveMinimum: 0, description: "MB per cell job"}
      points:
        type: array
        minItems: 1
        description: "the (omega, a) points"
        items:
          type: object
          additionalProperties: false
          required: [omega, a]
          properties:
            omega: {type: number, exclusiveMinimum: 0}
            a: {type: number, minimum: 0}
  quasi2d_dispersion:
    description: >
      the quasi-2D dispersion study (issue 14), run or collected by `snakemake quasi2d_dispersion`
      (workflow/rules/quasi2d_dispersion.smk, analysis/studies/dispersion1/plan.py)
    type: object
    additionalProperties: false
    properties:
      name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', description: "results folder under results/"}
      committed: {type: string, description: "folder of the committed per-point summaries (reused, not rerun)"}
      physics:
        type: object
        additionalProperties: false
        description: "the physics fixed for the whole study"
        properties:
          N: {type: integer, minimum: 2}
          e: {type: number, exclusiveMinimum: 0, maximum: 1}
          e_wall: {type: number, exclusiveMinimum: 0, maximum: 1}
          mu: {type: number, minimum: 0}
          kn: {type: number, exclusiveMinimum: 0}
          dt_fraction: {type: number, minimum: 1}
          transient: {type: number, minimum: 0}
          measure: {type: number, exclusiveMinimum: 0}
          samples_per_period: {type: integer, minimum: 1}
      prediction_windows:
        type: object
        additionalProperties: false
        description: "windows of the 1D column predictions (default 100 + 400 periods, 50 samples per period)"
        properties:
          transient: {type: number, minimum: 0}
          measure: {type: number, exclusiveMinimum: 0}
          samples_per_period: {type: integer, minimum: 1}
      wavelengths: {type: integer, minimum: 1, description: "a cell holds at least this many experimental wavelengths"}
      width_step: {type: number, exclusiveMinimum: 0, description: "widths are multiples of this (d)"}
      nprocs: {type: integer, minimum: 1, description: "MPI ranks per cell"}
      runtime: {type: number, exclusiveMinimum: 0, description: "minutes per cell job"}
      mem_mb: {type: number, exclusiveMinimum: 0, description: "MB per cell job"}
      rows:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [row, omega, gamma]
          properties:
            row: {type: string, pattern: '^[A-Za-z0-9_-]+\Z'}
            omega: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}]}
            gamma: {oneOf: [{type: number, exclusiveMinimum: 0}, {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}]}
            N: {oneOf: [{type: integer, minimum: 2}, {type: array, minItems: 1, items: {type: integer, minimum: 2}}]}
            seeds: {type: array, minItems: 1, items: {type: integer, minimum: 0}}
            width: {type: number, exclusiveMinimum: 0}
            min_width: {type: number, exclusiveMinimum: 0}
            kn: {type: number, exclusiveMinimum: 0}
            dt_fraction: {type: number, minimum: 1}
            mu: {type: number, minimum: 0}
            e: {type: number, exclusiveMinimum: 0, maximum: 1, description: "one-knob check: the restitution between beads (and with the frictionless side walls)"}
            e_wall: {type: number, exclusiveMinimum: 0, maximum: 1, description: "one-knob check: the restitution with the plate"}
            transient: {type: number, minimum: 0}
            measure: {type: number, exclusiveMinimum: 0}
  quasi2d_dispersion2:
    description: >
      the second quasi-2D dispersion study (issue 24): the rows of quasi2d_dispersion plus a
      per-row `wavelengths`; run point by point by studies/quasi2d_dispersion2/run.sh
      (workflow/rules/quasi2d_dispersion2.smk, analysis/studies/dispersion2/plan.py, detector.py)
    type: object
    additionalProperties: false
    properties:
      name: {$ref: "#/properties/quasi2d_dispersion/properties/name"}
      committed: {$ref: "#/properties/quasi2d_dispersion/properties/committed"}
      physics: {$ref: "#/properties/quasi2d_dispersion/properties/physics"}
      prediction_windows: {$ref: "#/properties/quasi2d_dispersion/properties/prediction_windows"}
      wavelengths: {$ref: "#/properties/quasi2d_dispersion/properties/wavelengths"}
      width_step: {$ref: "#/properties/quasi2d_dispersion/properties/width_step"}
      nprocs: {$ref: "#/properties/quasi2d_dispersion/properties/nprocs"}
      runtime: {$ref: "#/properties/quasi2d_dispersion/properties/runtime"}
      mem_mb: {$ref: "#/properties/quasi2d_dispersion/properties/mem_mb"}
      seconds_per_bead_step: {type: number, exclusiveMinimum: 0, description: "cost per bead-step for the plan's estimate (default: the median over the first study's cells)"}
      rows:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [row, omega]
          properties:
            row: {type: string, pattern: '^[A-Za-z0-9_-]+\Z'}
            omega: {$ref: "#/properties/quasi2d_dispersion/properties/rows/items/properties/omega"}
            gamma: {$ref: "#/properties/quasi2d_dispersion/properties/rows/items/properties/gamma"}
            gamma_ramp: {type: array, minItems: 3, maxItems: 3, items: {type: number, exclusiveMinimum: 0}, description: "a hysteresis row instead of gamma: [start, top, step], Γ up from start to top and back down, one segment per value (docs/quasi2d/hysteresis.md)"}
            periods_per_step: {type: integer, minimum: 24, description: "a hysteresis row: periods of each segment (8 skipped as transient, then at least 2 detector windows of 8)"}
            N: {$ref: "#/properties/quasi2d_dispersion/properties/rows/items/properties/N"}
            seeds: {type: array, minItems: 1, items: {type: integer, minimum: 0}}
            width: {type: number, exclusiveMinimum: 0}
            min_width: {type: number, exclusiveMinimum: 0}
            wavelengths: {type: integer, minimum: 1, description: "this row's cells hold at least this many experimental wavelengths"}
            kn: {type: number, exclusiveMinimum: 0}
            dt_fraction: {type: number, minimum: 1}
            mu: {type: number, minimum: 0}
            e: {type: number, exclusiveMinimum: 0, maximum: 1, description: "one-knob check: the restitution between beads (and with the frictionless side walls)"}
            e_wall: {type: number, exclusiveMinimum: 0, maximum: 1, description: "one-knob check: the restitution with the plate"}
            transient: {type: number, minimum: 0}
            measure: {type: number, exclusiveMinimum: 0}
  paper_readings:
    description: >
      the readings study of issue 25 (`snakemake paper_readings`, analysis/studies/readings/plan.py): the paper's
      statements under each reading of it, each changed alone from today's default
    type: object
    additionalProperties: false
    required: [N, omega, a, points]
    properties:
      name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', default: paper_readings, description: "results folder under results/ (letters, digits, '_' and '-')"}
      readings:
        description: "the readings to run: a list of names of analysis.studies.readings.plan.READINGS (default is always added)"
        type: array
        minItems: 1
        items: {type: string}
      N:
        description: "column sizes of the maps, a list of integers >= 6"
        type: array
        minItems: 1
        items: {type: integer, minimum: 6}
      omega: &pr_values
        description: "a list of numbers > 0, or a range {start, stop, step}"
        anyOf:
          - {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
          - type: object
            additionalProperties: false
            required: [start, stop, step]
            properties:
              start: {type: number, exclusiveMinimum: 0}
              stop: {type: number, exclusiveMinimum: 0}
              step: {type: number, exclusiveMinimum: 0}
      a: *pr_values
      transient: {type: number, minimum: 0, default: 100, description: "periods discarded before measuring, a number >= 0"}
      measure: {type: number, exclusiveMinimum: 0, default: 150, description: "periods measured, a number > 0"}
      samples_per_period: {type: integer, minimum: 2, default: 20, description: "samples per period, an integer >= 2"}
      dt: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-3, description: "time step of the stepped readings, a number in (0, 0.1]"}
      phase: {type: number, default: 0.0, description: "plate phase (radians) of the reading phase_fixed, in [0, 2 pi) (checked by analysis.studies.readings.plan)"}
      fit:
        description: "today's fit range, beads first .. N - last_from_top (at least 3 beads, checked by analysis.studies.readings.plan)"
        type: object
        additionalProperties: false
        default: {first: 3, last_from_top: 2}
        properties:
          first: {type: integer, default: 3}
          last_from_top: {type: integer, default: 2}
      points:
        description: "the named points of the table: a list of {name, N, omega, a}"
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [name, N, omega, a]
          properties:
            name: {type: string}
            N: {type: integer, minimum: 6}
            omega: {type: number, exclusiveMinimum: 0}
            a: {type: number, minimum: 0}
      batches: {type: integer, minimum: 1, default: 8, description: "jobs of the study (many scenes per process), an integer >= 1"}
      combos:
        description: "the readings in combination (issue 35, `snakemake paper_combos`, analysis/studies/readings/combos.py)"
        type: object
        additionalProperties: false
        properties:
          name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', default: combos, description: "results folder under results/<paper_readings.name>/"}
          physics:
            description: "the physics readings: a list of {e, e_wall (default e), model (cluster, tc or stepped; default cluster)}"
            type: array
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [e]
              properties:
                e: {type: number, exclusiveMinimum: 0, maximum: 1}
                e_wall: {type: number, exclusiveMinimum: 0, maximum: 1}
                model: {type: string, enum: [cluster, tc, stepped]}
          phase: {type: array, minItems: 1, items: {type: string, enum: [all, fixed, impact, max]}, description: "the phase readings"}
          z: {type: array, minItems: 1, items: {type: string, enum: [height, index]}, description: "the z of the fit"}
          fit: {type: array, minItems: 1, items: {type: string, enum: [paper, top, lower]}, description: "the fit ranges"}
          omega: *pr_values
          a: *pr_values
          batches: {type: integer, minimum: 1, default: 6, description: "jobs (one process each), an integer >= 1"}
  accuracy:
    description: >
      what accuracy costs in time (issue 5): scenes, ladders of methods and settings, and modes for
      `snakemake accuracy_cost` (analysis/studies/accuracy/).  A key left out takes config.yaml's value; an
      optional key inside a mode left out takes the `default` given here
    type: object
    additionalProperties: false
    properties:
      mode: {type: string, description: "the entry of accuracy.modes that `snakemake accuracy_cost` runs (full, quick, or one of your own)"}
      base:
        type: object
        description: "scene fields every accuracy scene starts from (checked by analysis.scene.Scene.from_dict)"
      scenes:
        description: "a mapping scene name (letters, digits, '_' and '-') -> scene fields, plus dense (true/false) and description"
        type: object
        minProperties: 1
        propertyNames: {pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z'}
        additionalProperties:
          type: object
          properties:
            dense: {type: boolean, description: "true or false: a dense scene (solid-like part, enduring contacts)"}
            description: {type: string}
      reference_order:
        description: "reference-solver ladders in the order they are tried as the scene's reference: a list of cluster, tc"
        type: array
        minItems: 1
        items: {enum: [cluster, tc]}
      criteria:
        type: object
        additionalProperties: false
        properties:
          rel_tol: {type: number, exclusiveMinimum: 0, maximum: 1, description: "relative tolerance on beta (and on the sigma profile), a number in (0, 1]"}
          n_sigma: {type: number, exclusiveMinimum: 0, maximum: 10, description: "statistical floor in combined standard errors, a number in (0, 10]"}
          beta_zero: {type: number, exclusiveMinimum: 0, description: "a |beta| below this is zero (rigid or resting column), a number > 0"}
      modes:
        description: "a mapping mode name -> its settings"
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [transient, window, seeds, ladders]
          properties:
            transient: {type: number, minimum: 0, description: "periods discarded before measuring, a number >= 0"}
            window: {type: number, exclusiveMinimum: 0, description: "measured periods of every ladder run, a number > 0"}
            seeds: {type: integer, minimum: 1, description: "independent runs (seeds) per setting, an integer >= 1"}
            best:
              description: "the best answer's runs (left out: window 4 x the mode's window, seeds 2 x its seeds)"
              type: object
              additionalProperties: false
              properties:
                window: {type: number, exclusiveMinimum: 0, description: "measured periods of the best answer's runs, a number > 0"}
                seeds: {type: integer, minimum: 1, description: "runs of the best answer, an integer >= 1"}
            windows:
              description: "windows (periods) of the window ladder: a list of numbers > 0"
              type: array
              items: {type: number, exclusiveMinimum: 0}
              default: []
            max_events_per_period: {type: integer, minimum: 1, default: 10000000, description: "event budget of the reference-solver runs, an integer >= 1"}
            max_cpu_seconds: {type: number, exclusiveMinimum: 0, description: "CPU seconds after which a setting's remaining seeds are skipped, a number > 0 (left out: no cap)"}
            scenes:
              description: "only these scenes (names of accuracy.scenes)"
              type: array
              items: {type: string}
            ladders:
              description: "a mapping method (tc, cluster, stepped, lammps_hooke, lammps_hertz) -> its ladder"
              type: object
              additionalProperties: false
              properties:
                tc: &acc_ladder
                  type: object
                  additionalProperties: false
                  required: [values]
                  properties:
                    values: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}, description: "the settings (the TC time, v_stick or dt), a non-empty list of numbers > 0"}
                    seeds: {type: integer, minimum: 1}
                    window: {type: number, exclusiveMinimum: 0}
                    transient: {type: number, minimum: 0}
                cluster: *acc_ladder
                stepped: *acc_ladder
                lammps_hooke: &acc_lammps
                  type: object
                  additionalProperties: false
                  properties:
                    kn: {type: array, items: {type: number, minimum: 1}, default: [], description: "stiffnesses, a list of numbers >= 1"}
                    dt_fraction: {type: array, items: {type: number, minimum: 1}, default: [50], description: "dt = (two-body contact time) / dt_fraction, a list of numbers >= 1 (crossed with kn)"}
                    extra: {type: array, items: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: 1}}, default: [], description: "extra [kn, dt_fraction] pairs"}
                    seeds: {type: integer, minimum: 1}
                    window: {type: number, exclusiveMinimum: 0}
                    transient: {type: number, minimum: 0}
                lammps_hertz: *acc_lammps
  layer3d:
    description: >
      the 3D vibrated layer (a box L_x × L_y, Bizon et al. 1998), run by `snakemake layer3d`:
      one job per cell, MPI ranks from `nprocs` (workflow/rules/layer3d.smk, analysis/cells/layer3d/)
    type: object
    additionalProperties: false
    properties:
      name: {type: string, pattern: '^[A-Za-z0-9][A-Za-z0-9_-]*\Z', description: "results folder under results/"}
      runtime: {type: number, exclusiveMinimum: 0, maximum: 100000, description: "minutes per cell job (scheduler)"}
      mem_mb: {type: number, exclusiveMinimum: 0, maximum: 10000000, description: "MB per cell job"}
      segment_periods: {type: integer, minimum: 1, maximum: 100000, description: "periods between restart files"}
      study_nprocs: {type: integer, minimum: 1, maximum: 100000, description: "MPI ranks of each cell of the 3D study's plan (`snakemake bizon3d`) here, instead of the plan's (a resource, not physics: recorded in the summary)"}
      defaults: {$ref: "#/$defs/layer3d_cell", description: "settings every cell starts from (the benchmark's otherwise)"}
      cells:
        type: array
        maxItems: 1000
        description: "the cells: an id and the settings that differ from `defaults`"
        items:
          allOf:
            - {$ref: "#/$defs/layer3d_cell"}
            - {type: object, required: [id]}
