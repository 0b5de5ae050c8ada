# config/accuracy.yaml: the accuracy study's section (not part of the default campaign).  The
# workflow reads it when the campaign config has no `accuracy:` of its own (a campaign's own
# section is laid over this one, key by key); see config/README.md.
#
# accuracy: what accuracy costs in time (issue 5; analysis/accuracy.py).  Not part of the default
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
