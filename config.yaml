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

# accuracy: what accuracy costs in time (issue 5; analysis/studies/accuracy/).  Not part of the default
# target; run it with
#   snakemake --profile workflow/profiles/local accuracy_cost                          # mode below
#   snakemake --profile workflow/profiles/local accuracy_cost --config 'accuracy={mode: quick}'
# Results: results/accuracy/<mode>/ (accuracy.csv, pareto_<scene>.png, verdict_<scene>.md, summary.md).
# Every (scene, method, setting) is an ensemble of `seeds` independent runs (random initial gaps),
# each `transient` + `window` periods; errors are against the scene's best converged answer (the
# first converged ladder of reference_order at its finest setting, re-run with best.window x
# best.seeds).  The `full` mode takes about 1.4 CPU hours (76 min on 2 cores; LAMMPS at kn = 1e7 dominates);
# `precise` (the fluidized point with 8 x 800-period ensembles) about 30 CPU minutes; `quick` a few
# minutes.
accuracy:
  mode: full
  base: {N: 10, omega: 0.9, a: 2.0, plate_law: sin, samples_per_period: 20, initial: random, initial_gap: 0.5}
  scenes:
    fluid:     {e: 0.95, e_wall: 0.95, dense: false, description: "fluidized point (paper Fig. 3(a) parameters), e = e' = 0.95"}
    dense_e08: {e: 0.8, e_wall: 0.8, dense: true, description: "the same point at e = e' = 0.8"}
    dense_e07: {e: 0.7, e_wall: 0.7, dense: true, description: "the same point at e = e' = 0.7"}
    dense_e05: {e: 0.5, e_wall: 0.5, dense: true, description: "the same point at e = e' = 0.5"}
    resting:   {a: 1.0, e: 0.95, e_wall: 0.95, dense: true, description: "resting column, Gamma = 0.81 < 1"}
    p2T:       {omega: 1.15, a: 3.75, e: 0.95, e_wall: 0.95, dense: false, description: "paper Fig. 3(d) point (period 2T in the paper), Gamma = 4.96"}
    p2T_e08:   {omega: 1.15, a: 3.75, e: 0.8, e_wall: 0.8, dense: true, description: "the Fig. 3(d) point at e = e' = 0.8, Gamma = 4.96"}
  reference_order: [cluster, tc]     # reference-solver ladders tried, in order, as the scene's reference
  criteria:
    rel_tol: 0.02                    # beta within 2 % (sigma profile within 2 % RMS when beta_best = 0) ...
    n_sigma: 2.0                     # ... or within 2 combined standard errors (the statistical floor)
    beta_zero: 1.0e-6                # |beta| below this is 0 (rigid or resting column)
  modes:
    full:
      transient: 100
      window: 200
      seeds: 4
      best: {window: 1600, seeds: 8}
      windows: [50, 100, 200, 400, 800, 1600]   # the reference setting with these windows (statistics)
      max_events_per_period: 3000000             # a TC rung needing more is recorded as failed (cost)
      max_cpu_seconds: 900                       # after this, a setting's remaining seeds are skipped
      ladders:
        tc: {values: [1.0e-3, 3.0e-4, 1.0e-4, 3.0e-5, 1.0e-5]}
        cluster: {values: [1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]}
        stepped: {values: [1.0e-2, 1.0e-3, 1.0e-4]}
        # sparse LAMMPS subsets (the full 4 x 3 product per contact law is ~3x the cost): kn at
        # dt_fraction 50, and dt_fraction 20 and 100 at kn = 1e5; 3 seeds x 150 periods
        lammps_hooke: {kn: [1.0e+4, 1.0e+5, 1.0e+6, 1.0e+7], dt_fraction: [50], extra: [[1.0e+5, 20], [1.0e+5, 100]], seeds: 3, window: 150}
        lammps_hertz: {kn: [1.0e+4, 1.0e+5, 1.0e+6, 1.0e+7], dt_fraction: [50], seeds: 3, window: 150}
    precise:                                   # the fluidized point only, long ensembles (beta to ~2 %)
      scenes: [fluid]
      transient: 100
      window: 800
      seeds: 8
      best: {window: 1600, seeds: 16}
      windows: [200, 800, 3200]
      max_events_per_period: 3000000
      max_cpu_seconds: 1800
      ladders:
        tc: {values: [1.0e-4, 1.0e-5]}
        cluster: {values: [1.0e-4, 1.0e-6]}
        stepped: {values: [1.0e-2, 1.0e-3, 1.0e-4]}
        lammps_hooke: {kn: [1.0e+4, 1.0e+5, 1.0e+6], dt_fraction: [50]}   # kn = 1e7 would cost ~45 CPU min
        lammps_hertz: {kn: [1.0e+4, 1.0e+5, 1.0e+6], dt_fraction: [50]}
    quick:
      transient: 20
      window: 30
      seeds: 2
      best: {window: 120, seeds: 3}
      windows: [15, 30, 60]
      max_events_per_period: 300000
      max_cpu_seconds: 60
      ladders:
        tc: {values: [1.0e-3, 1.0e-4]}
        cluster: {values: [1.0e-3, 1.0e-5]}
        stepped: {values: [1.0e-2, 1.0e-3]}
        lammps_hooke: {kn: [1.0e+4, 1.0e+5], dt_fraction: [50]}
        lammps_hertz: {kn: [1.0e+4], dt_fraction: [50]}

# quasi2d: the quasi-2D vertical cell (issue 8), the direct test of lambda = 2 pi d / beta.
# Not part of the default target (each point is ~5-20 CPU minutes); run it with
#   snakemake --profile workflow/profiles/local quasi2d
# Results: results/<name>/ (comparison.csv, lambda_measured_vs_predicted.png, figures/ with the
# space-time images of h(x, t) and the structure factors; q2d/<point>/ the LAMMPS runs).
# The cell: periodic in x, width W, N layers, thin 3D cell between frictionless walls (gap 1.1 d),
# friction mu = 0.5 with rotation, the same plate law and e, e' as the 1D column (analysis/cells/quasi2d/).
quasi2d:
  name: quasi2d              # results folder under results/
  N: 10                      # layers of beads
  width: 160                 # cell width W (units d): >= 5 predicted wavelengths where measured
  seed: 1                    # seed of the packing's jitter (an integer; recorded in each result)
  transient: 50              # periods
  measure: 100               # periods (stroboscopic surface once per period and per 2 periods)
  samples_per_period: 20
  kn: 1.0e+4                 # normal stiffness of the soft contacts
  dt_fraction: 50            # dt = t_c / dt_fraction
  nprocs: 2                  # MPI ranks per cell (SLURM: --ntasks)
  e: 0.95
  e_wall: 0.95
  runtime: 600               # minutes per cell job (scheduler)
  mem_mb: 4000
  points:                    # (omega, a); the first is below the paper's onset (a omega)_c ~ 1.75 + ...
    - {omega: 0.9, a: 2.0}   # a omega = 1.8: the paper's line gives lambda ~ 0.9 d: a flat surface expected
    - {omega: 0.9, a: 2.8}   # a omega = 2.52, paper lambda ~ 13 d
    - {omega: 1.0, a: 3.0}   # a omega = 3.0,  paper lambda ~ 22 d
    - {omega: 1.1, a: 3.2}   # a omega = 3.52, paper lambda ~ 31 d

# quasi2d_dispersion: the quasi-2D dispersion study (issue 14): lambda(f), lambda(N), the pattern
# diagram and robustness, against the experimental relation and every 2 pi d/beta prediction.
# Not part of the default target (each point is 5-30 CPU minutes on one rank); run or collect it with
#   snakemake --profile workflow/profiles/local --cores 1 quasi2d_dispersion
# One job per point (results/<name>/points/<id>/summary.json); a point already committed under
# `committed` with the same parameters is copied, not rerun.  Then dispersion.csv, the figures and
# table.md.  The physics below is fixed for the whole study (never tuned toward a wavelength);
# a robustness row changes one knob (kn, dt_fraction, mu) and says so in the point id.
quasi2d_dispersion:
  name: quasi2d_dispersion   # results folder under results/
  committed: studies/quasi2d_dispersion/points   # committed per-point summaries
  physics:
    N: 10                    # layers (H = N d in the experimental relation)
    e: 0.7                   # bead-bead restitution
    e_wall: 0.7              # bead-plate restitution
    mu: 0.5                  # friction (with rotation); 0 = no friction and no rotation
    # kn and dt_fraction: the FIRST study's settings, which its committed cells ran at (kept so
    # that they stay committed, not rerun).  The quasi-2D default since issue 23 is dt_fraction 15
    # (kn 1e4): analysis.cells.quasi2d.cell.DEFAULT_CONTACT, docs/quasi2d/cost.md; a new study leaves
    # these two keys out (or sets them) to run at the default.
    kn: 1.0e+4               # normal stiffness
    dt_fraction: 50          # dt = t_c / dt_fraction
    transient: 50            # periods before the measuring window
    measure: 100             # periods measured
    samples_per_period: 20
  wavelengths: 5             # W >= 5 experimental wavelengths unless a row gives width
  width_step: 10             # widths are rounded up to multiples of 10 d
  nprocs: 1                  # MPI ranks per cell
  runtime: 240               # minutes per cell job (scheduler)
  mem_mb: 4000
  rows:                      # in the order of value; inside a row, all points of seed 1 first
    - {row: f, omega: [0.8, 1.0, 1.2, 1.4], gamma: 3.0, seeds: [1, 2]}                # lambda(f)
    - {row: N, omega: 1.0, gamma: 3.0, N: [5, 10, 15, 20], seeds: [1, 2], min_width: 190}  # lambda(N)
    - {row: pattern, omega: 1.0, gamma: [2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0], seeds: [1]}
    - {row: pattern, omega: 1.2, gamma: [2.0, 3.0, 4.0, 5.0, 6.0], seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 3.0, width: 380, seeds: [1]}                  # 2W
    - {row: robust, omega: 1.0, gamma: 3.0, N: 5, width: 380, seeds: [1]}            # 2W of N = 5 (omega = 1.2 has no ripple)
    - {row: robust, omega: 1.0, gamma: 3.0, kn: 1.0e+5, seeds: [1]}                  # kn x 10
    - {row: robust, omega: 1.0, gamma: 3.0, dt_fraction: 100, seeds: [1]}            # dt / 2
    - {row: robust, omega: 1.0, gamma: 3.0, mu: 0, seeds: [1]}                       # no friction

# quasi2d_dispersion2: the second quasi-2D dispersion study (issue 24): the detector of
# analysis/quasi2d/detector.py, fixed before these cells ran (docs/quasi2d/second_study.md), on
# the half-density surface of heights.npz (6 highest beads per slice, 4 phases per period).  Not
# part of the default target.  Rows in the order of value (docs/quasi2d/second_study.md, "Plan"):
# first the cells that add points with lambda +- error at mode >= 5, then lambda(N) saturation
# and the f/4 onset, then more seeds, then the rest of the pattern diagram.  Run point by point:
#   studies/quasi2d_dispersion2/run.sh /work/main
# (python -m analysis.quasi2d.study2 plan | table | run ID).
quasi2d_dispersion2:
  name: quasi2d_dispersion2
  committed: studies/quasi2d_dispersion2/points
  physics:                   # the first study's physics at the cost issue's new default dt = t_c/15
    N: 10
    e: 0.7
    e_wall: 0.7
    mu: 0.5
    kn: 1.0e+4
    dt_fraction: 15           # the cost issue's new default (issue 23, commit 07fa4b6)
    transient: 50
    measure: 100
    samples_per_period: 20
  wavelengths: 10            # N <= 10: W >= 10 experimental wavelengths; rows with N >= 15 give 5
  width_step: 10
  nprocs: 1
  runtime: 480
  mem_mb: 4000
  rows:
    # 1. new points with lambda +- error at mode >= 5 (seed 1), cheapest first
    - {row: N, omega: 1.0, gamma: 3.0, N: 7, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 15, wavelengths: 5, seeds: [1]}
    - {row: f, omega: 1.4, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 1.2, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.9, gamma: 3.0, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 20, wavelengths: 5, transient: 100, seeds: [1]}
    - {row: f, omega: 1.0, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.8, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.7, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.6, gamma: 3.0, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 5, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 30, wavelengths: 5, transient: 100, seeds: [1]}
    # 2. lambda(N) saturation: 2W at N = 15 and 20 (an undulation follows W, a ripple keeps lambda)
    - {row: robust, omega: 1.0, gamma: 3.0, N: 15, width: 480, seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 3.0, N: 20, width: 560, transient: 100, seeds: [1]}
    # 3. the f/4 onset (experiment: Gamma ~ 5.7-6) with a contact 10x stiffer, one convergence check
    - {row: pattern, omega: 1.0, gamma: [5.5, 6.0, 6.5, 7.0], kn: 1.0e+5, wavelengths: 5, seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 6.0, kn: 3.0e+5, wavelengths: 5, seeds: [1]}
    - {row: pattern, omega: 1.2, gamma: [5.5, 6.0, 6.5, 7.0], kn: 1.0e+5, wavelengths: 5, seeds: [1]}
    # 4. seeds 2 and 3 of lambda(f) and lambda(N)
    - {row: N, omega: 1.0, gamma: 3.0, N: [7], seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 15, wavelengths: 5, seeds: [2, 3]}
    - {row: f, omega: [1.4, 1.2, 0.9, 1.0, 0.8], gamma: 3.0, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 20, wavelengths: 5, transient: 100, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 5, seeds: [2, 3]}
    - {row: f, omega: [0.7, 0.6], gamma: 3.0, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 30, wavelengths: 5, transient: 100, seeds: [2, 3]}
    # 5. the rest of the pattern diagram (5 wavelengths; 2 seeds next to the f/2 onset)
    - {row: pattern, omega: [1.0, 1.2], gamma: [2.0, 3.5, 4.0, 4.5, 5.0], wavelengths: 5, seeds: [1]}
    - {row: pattern, omega: [1.0, 1.2], gamma: [2.5, 3.0], wavelengths: 5, seeds: [1, 2]}
    # 6. one-knob checks where experiment has waves and the first study's cells had none (omega = 1.4)
    #   (a transient of 200 periods at omega = 1.4 is not a row: its point id would be the
    #   base point's, which the plan refuses; the id does not carry the transient yet)
    - {row: robust, omega: 1.4, gamma: 3.0, width: 560, seeds: [1]}
    # 7. one-knob checks at omega = 1.2, Gamma = 3, where the cell shows no wave (N10_w1.2_G3_W320_s1):
    #    the restitution between beads (and with the side walls) e = 0.8 and 0.9 instead of 0.7
    - {row: robust, omega: 1.2, gamma: 3.0, e: 0.8, seeds: [1]}
    - {row: robust, omega: 1.2, gamma: 3.0, e: 0.9, seeds: [1]}
    # 8. the hysteresis of the f/2 onset (experiment: ~2.6 up, ~2.2 down): Gamma 2.0 -> 3.2 -> 2.0 in
    #    steps of 0.1, 24 periods each, in one run (docs/quasi2d/hysteresis.md; 5 wavelengths)
    - {row: hysteresis, omega: 1.0, gamma_ramp: [2.0, 3.2, 0.1], periods_per_step: 24, wavelengths: 5, seeds: [1]}

# paper_readings: why our beta is ~15 x smaller than the paper's (issue 25): the paper's statements
# under each reading of it, changed alone from today's default (analysis/studies/readings/plan.py; scored by the
# rules of analysis/studies/readings/rules.py, fixed before the runs).  Not part of the default target:
#   snakemake --profile workflow/profiles/local paper_readings
# Results: results/<name>/ (rows.csv, scores.csv, statements.csv, block.md); the section
# "Why our beta differs from the paper's" in docs/paper/readings.md is generated from them by
#   python -m analysis.readings_doc            (--check: exit 1 when the page differs)
paper_readings:
  name: paper_readings       # results folder under results/
  readings: [default, e_0.9, e_0.85, e_0.8, e_0.7, stepped_approaching, stepped_every_pair,
             phase_fixed, phase_impact, phase_max, gaps, top_half, bead_index, log10]
  N: [10, 12, 14]
  omega: {start: 0.8, stop: 1.31, step: 0.06}   # 9 frequencies (the campaign's maps: step 0.03)
  a: {start: 0.99, stop: 5.07, step: 0.34}      # 13 amplitudes (the campaign's: step 0.17)
  transient: 100             # periods discarded
  measure: 150               # periods measured (the paper: "about 100 T")
  samples_per_period: 20
  dt: 1.0e-3                 # the stepped readings' time step (the paper's)
  phase: 0.0                 # plate phase (radians, [0, 2 pi)) of the reading phase_fixed
  fit: {first: 3, last_from_top: 2}   # today's fit range, beads 3 .. N-2
  points:                    # the two named points of the table (beta and lambda of every reading)
    - {name: "Fig. 3(b)", N: 10, omega: 0.925, a: 2.5}
    - {name: "Fig. 3(c)", N: 10, omega: 1.15, a: 2.0}
  batches: 8                 # jobs (one process each, ~300 scenes per process)
