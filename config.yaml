# The default campaign: `make run` (or `snakemake --profile workflow/profiles/local`).
#
# A campaign is a table of scenes.  `base` is the scene every row starts from;
# each entry of `grids` expands to the Cartesian product of its columns.  Every
# scene is checked (workflow/schemas/config.schema.yaml, then
# analysis.scene.Scene.from_dict) before any job starts; a bad key or value
# stops the run with a message naming the key.  Units: m = d = g = 1.
#
# Results: results/<campaign>/<solver>/N~<N>_e~<e>_e_wall~<e'>/omega~<w>_a~<a>_seed~<s>[_<col>~<v>...]/
# Everything aggregated: results/<campaign>/campaign.csv; figures: results/<campaign>/figures/.

# campaign: name of the campaign; results go to results/<campaign>/.
campaign: default

# description: free text, shown in the report.
description: >
  Reproduction of Sano (2014), Sec. 2: β maps in the (ω, a) plane for
  N = 10, 12, 14 at e = e′ = 0.95 (18 × 25 cells each, reference solver; seed ensembles of 7 and
  28 runs per cell on the ridge of β), a regime atlas over e and N, the trajectories of Fig. 3, and a
  LAMMPS-vs-reference cross-check.

# base: the scene every row starts from.  Any field of analysis.scene.Scene:
base:
  geometry: column1d        # column1d (the paper's 1D column) or quasi2d
  plate_law: sin            # plate z_p = a sin(omega t) (the paper's); or one_minus_cos
  transient: 100            # periods discarded before measuring
  measure: 300              # periods measured (the paper: "about 100 T")
  samples_per_period: 20    # samples per period for zbar_i and sigma_i
  seed: 1                   # random seed (initial state when initial = random)
  initial: touching         # touching column on the plate, or random gaps
  solver: reference         # reference (event-driven hard spheres) or lammps (soft spheres)
  reference:                # reference-solver settings (analysis.scene.ReferenceSettings)
    method: exact           #   exact (event-driven) or stepped (the paper's dt scheme)
    regularization: cluster #   cluster, tc or none: what makes inelastic collapse well-posed
                            #   (cluster: enduring contacts below v_stick; converged, and what stiff
                            #   LAMMPS columns approach -- see `snakemake accuracy_cost`)
    v_stick: 1.0e-4         #   cluster threshold speed
    tc: 1.0e-4              #   TC-model time (regularization: tc)
    max_events_per_period: 1000000  # event budget: a scene needing more (Zeno state,
                            #   inelastic collapse) is marked failed instead of running for hours
  lammps:                   # LAMMPS settings (analysis.scene.LammpsSettings)
    normal: hooke           #   hooke or hertz contact
    kn: 1.0e+5              #   normal stiffness (units m g / d)
    dt_fraction: 50         #   dt = contact time / dt_fraction
    nprocs: 1               #   MPI ranks (1 for a 1D column)

# grids: list of grids.  Keys of a grid:
#   name         identifier of the grid (letters, digits, _ and -)
#   use          which figures it feeds: maps (beta maps, maxima, lambda fits),
#                atlas (regime atlas over e and N), crosscheck (LAMMPS vs reference)
#   points       optional list of explicit points (mappings column -> value),
#                multiplied with the other columns
#   <column>     a value, a list of values, or a range {start, stop, num} /
#                {start, stop, step}.  Columns: the Scene fields (N, omega, a,
#                e, e_wall, solver, seed, transient, measure, samples_per_period,
#                plate_law, initial, ...) and the solver settings as
#                reference_<key> / lammps_<key> (reference_tc, lammps_kn, ...).
#                e_wall: e  ties e' to e.
grids:
  - name: maps
    use: [maps]
    N: [10, 12, 14]
    e: 0.95
    e_wall: e
    omega: {start: 0.8, stop: 1.31, step: 0.03}    # 18 frequencies
    a: {start: 0.99, stop: 5.07, step: 0.17}       # 25 amplitudes (1350 scenes for the 3 maps); below
                                                   # a = 1.5 the crest of beta runs on at omega > 1

  - name: maps_seeds            # seed ensembles on the strip where beta peaks (the ridge above the
    use: [maps]                 # period-T region, Gamma ~ 1.6-2.2; README "What the model gives")
    N: [10, 12, 14]
    e: 0.95
    e_wall: e
    omega: {start: 0.8, stop: 1.31, step: 0.03}    # the cells of the maps above ...
    a: {start: 0.99, stop: 5.07, step: 0.17}
    where: {Gamma: {min: 1.4, max: 3.0}}           # ... with 1.4 <= a omega^2 <= 3.0 (162 per N)
    initial: random             # independent samples: random initial gaps (the seed sets them)
    seed: {start: 1, stop: 6, step: 1}             # 6 seeds + the touching run of the map = 7 per cell

  - name: maps_ridge            # the crest of that ridge, where the candidate maxima sit: 21 more
    use: [maps]                 # seeds, 28 runs per cell (errors halved again)
    N: [10, 12, 14]
    e: 0.95
    e_wall: e
    omega: {start: 0.8, stop: 1.31, step: 0.03}
    a: {start: 0.99, stop: 5.07, step: 0.17}
    where: {Gamma: {min: 1.55, max: 2.05}}         # 51 cells per N
    initial: random
    seed: {start: 7, stop: 27, step: 1}

  - name: fig3                  # the paper's Fig. 3 points at N = 10 (their regimes are compared)
    N: 10
    e: 0.95
    e_wall: e
    points:
      - {omega: 0.9, a: 2.0}
      - {omega: 0.925, a: 2.5}
      - {omega: 0.975, a: 2.75}
      - {omega: 1.15, a: 2.0}
      - {omega: 1.15, a: 3.75}
      - {omega: 1.2, a: 4.0}
      - {omega: 1.1, a: 4.5}

  - name: atlas
    use: [atlas]
    N: [6, 8, 10, 14, 20]
    e: [0.5, 0.7, 0.8, 0.9, 0.95, 0.99]
    e_wall: e
    transient: 50              # dense columns cost ~N T / tc events per period (TC model):
    measure: 150               # shorter windows keep the atlas inside the laptop budget
    points:
      - {omega: 0.925, a: 2.5}   # paper Fig. 3(b): solid-like below, dilated above at N = 10
      - {omega: 1.15, a: 2.0}    # paper Fig. 3(c)

  - name: crosscheck
    use: [crosscheck]
    solver: [reference, lammps]
    N: 10
    e: 0.95
    e_wall: e
    points:
      - {omega: 0.9, a: 2.0}     # paper Fig. 3(a): regular, period T
      - {omega: 1.15, a: 2.0}    # paper Fig. 3(c): fluidized upper part

# trajectories: points whose z_i(t) is plotted over a few periods (paper Fig. 3);
# each a mapping of columns, with an optional label.
trajectories:
  - {label: "(a)", N: 10, omega: 0.9, a: 2.0}
  - {label: "(b)", N: 10, omega: 0.925, a: 2.5}
  - {label: "(c)", N: 10, omega: 1.15, a: 2.0}
  - {label: "(d)", N: 10, omega: 1.15, a: 3.75}
  - {label: "(e)", N: 10, omega: 1.2, a: 4.0}
  - {label: "(e')", N: 10, omega: 1.1, a: 4.5}

# figures: settings of the figures.
figures:
  trajectories:
    periods: 4                 # periods shown (after the base transient)
    samples_per_period: 100    # samples per period in the plot
  maxima:
    size: 3                    # neighbourhood of the maximum filter (3 = the 8 neighbours)
    n_sigma: 1.0               # a maximum must exceed each neighbour by n_sigma error bars (each side)
    include_edge: false        # keep maxima on the grid's edge
  lambda:
    min_points: 3              # fewest maxima for a least-squares line
  atlas:
    solid_gap: 0.35            # solid-like: mean gap between neighbours <= 0.35 d ...
    min_solid: 3               # ... over at least 3 beads from the bottom ...
    skip_bottom: 1             # ... above bead 1 (kicked by the plate);
    dilated_gap: 0.5           # dilated upper part: mean gap >= 0.5 d (analysis/maps.py)

# retry_failed: re-run failed scenes when the workflow starts again.
retry_failed: true

# keep_lammps_files: keep each LAMMPS scene's input, log and dump in its folder.
keep_lammps_files: false

# resources: per-job scheduler resources (local runs and SLURM).  A batch job gets at least
# these, more when its cost estimate asks for it (analysis/campaign/batches.py).
resources:
  reference: {mem_mb: 1000, runtime: 30}    # MB, minutes
  lammps: {mem_mb: 2000, runtime: 120}

# batching: scenes per job.  Each solver's scenes are cut into batches of about target_seconds
# of estimated wall time (cluster_target_seconds under the SLURM profile, which sets cluster:
# true); one job runs one batch in one process and writes one result.json per scene.  Batch keys
# are hashes of their scenes: adding grid points reruns only the batches they fall into.
batching:
  target_seconds: 30            # local runs
  cluster_target_seconds: 240   # SLURM (a few minutes per job)
  reference: {max_scenes: 2000} # most scenes in one job
  lammps: {max_scenes: 1}       # one job per scene (expensive, may use MPI)

# limits: checked for every scene before any job starts (analysis/checks.py).
limits:
  memory_gb: 16              # a scene whose estimated memory (sample arrays) exceeds this many GB is refused
